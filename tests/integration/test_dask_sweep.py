"""A sweep on a real ``dask.distributed`` cluster gives the same numbers as the local run.

The scheduler and two single-threaded worker processes are started as separate processes on loopback
(the ``dask`` command of this interpreter's environment, so the workers import the same rotor_rig), and
torn down afterwards even when a test fails. The scheduler picks its own free port and writes it to a
scheduler file; readiness is a connected client seeing both workers, never a fixed sleep.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from rotor_rig import cli
from rotor_rig.config import load_config
from rotor_rig.errors import ClusterError
from rotor_rig.sweep_io import load_sweep
from rotor_rig.sweep_runner import run_sweep
from rotor_rig.sweeps import SweepSpec

START_TIMEOUT_S = 90.0  # a cold worker imports numpy, scipy and numba; 2 cores, CI noise
STOP_TIMEOUT_S = 10.0
# A mixed set: continuation both ways and fixed starts, short runs; 4000-4500 rpm crosses the rub onset.
SHORT = {"transient_revs": 30, "recorded_revs": 32, "chaos_revs": 64}


def _dask_command(role: str) -> list[str]:
    exe = Path(sys.executable).with_name("dask")
    if exe.is_file():
        return [str(exe), role]
    module = {"scheduler": "distributed.cli.dask_scheduler", "worker": "distributed.cli.dask_worker"}[role]
    return [sys.executable, "-m", module]


def _stop(proc: subprocess.Popen) -> None:
    """Terminate ``proc`` and everything in its session (a worker's nanny spawns the worker processes)."""
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=STOP_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=STOP_TIMEOUT_S)
    except ProcessLookupError:
        pass


@pytest.fixture(scope="module")
def cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """Address ``tcp://127.0.0.1:PORT`` of a scheduler with two single-threaded worker processes."""
    from distributed import Client

    tmp = tmp_path_factory.mktemp("dask")
    sched_file = tmp / "scheduler.json"
    # One numba thread per worker process: two processes on two cores already fill the machine.
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1"}
    procs: list[subprocess.Popen] = []
    logs = [open(tmp / name, "w") for name in ("scheduler.log", "worker.log")]
    try:
        procs.append(subprocess.Popen(
            # --idle-timeout and the workers' --death-timeout end the cluster on their own should this
            # process be killed before its teardown runs.
            [*_dask_command("scheduler"), "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(sched_file), "--idle-timeout", "300"],
            env=env, cwd=tmp, stdout=logs[0], stderr=subprocess.STDOUT, start_new_session=True))
        deadline = time.monotonic() + START_TIMEOUT_S
        address = None
        while address is None:
            # The file appears once the scheduler listens; reading it is the readiness check.
            if sched_file.is_file():
                try:
                    address = json.loads(sched_file.read_text())["address"]
                except (json.JSONDecodeError, KeyError):
                    address = None
            if procs[0].poll() is not None:
                pytest.fail(f"dask scheduler exited: {(tmp / 'scheduler.log').read_text()[-2000:]}")
            if time.monotonic() > deadline:
                pytest.fail("dask scheduler did not write its address in time")
            if address is None:
                time.sleep(0.05)
        procs.append(subprocess.Popen(
            [*_dask_command("worker"), address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard",
             "--local-directory", str(tmp / "work"), "--death-timeout", "60"],
            env=env, cwd=tmp, stdout=logs[1], stderr=subprocess.STDOUT, start_new_session=True))
        with Client(address, timeout=START_TIMEOUT_S, set_as_default=False) as client:
            try:
                client.wait_for_workers(2, timeout=START_TIMEOUT_S)
            except TimeoutError:
                pytest.fail(f"dask workers did not start: {(tmp / 'worker.log').read_text()[-2000:]}")
            # The workers must import this checkout's rotor_rig, not another installation.
            import rotor_rig

            where = client.run(lambda: __import__("rotor_rig").__file__)
            assert set(where.values()) == {rotor_rig.__file__}
        yield address
    finally:
        for proc in reversed(procs):
            _stop(proc)
        for f in logs:
            f.close()


@pytest.mark.parametrize("initial", ["continuation", "fixed"])
def test_dask_results_identical_to_local(cluster: str, initial: str) -> None:
    cfg = load_config()
    spec = SweepSpec.from_range("speed", 4000, 4500, 100, initial=initial, **SHORT)
    ticks: list[tuple[int, int]] = []
    remote = run_sweep(cfg, spec, scheduler=cluster, progress=lambda d, t: ticks.append((d, t)))
    local = run_sweep(cfg, spec, workers=1)
    assert remote.same_runs(local)
    assert remote.scheduler.startswith(f"dask {cluster}")
    n = len(local.points)
    assert ticks and ticks[-1] == (n, n)
    assert [d for d, _ in ticks] == sorted(d for d, _ in ticks)


def test_cli_scheduler_writes_the_same_file(cluster: str, tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    common = ["sweep", "gap", "--start", "4e-4", "--stop", "5e-4", "--step", "5e-5", "--initial", "fixed",
              "--transient-revs", "30", "--recorded-revs", "32", "--chaos-revs", "64", "--json"]
    assert cli.main([*common, "--out", str(tmp_path / "dask"), "--scheduler", cluster]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["values"] == 3
    assert cli.main([*common, "--out", str(tmp_path / "local"), "--workers", "1"]) == 0
    capsys.readouterr()
    assert load_sweep(tmp_path / "dask").same_runs(load_sweep(tmp_path / "local"))


def test_unreachable_scheduler_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import socket

    # A port that was free a moment ago: nothing listens there.
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    spec = SweepSpec.from_range("speed", 4000, 4000, 100, **SHORT)
    with pytest.raises(ClusterError, match="cannot connect to the Dask scheduler"):
        run_sweep(load_config(), spec, scheduler=address, connect_timeout_s=1.0)
    code = cli.main(["sweep", "speed", "--start", "4000", "--stop", "4000", "--step", "100", "--out",
                     str(tmp_path), "--scheduler", address, "--connect-timeout", "1"])
    err = capsys.readouterr().err
    assert code == 1
    lines = [line for line in err.splitlines() if line.strip() and "sweep [" not in line]
    assert len(lines) == 1 and address in lines[0] and "Traceback" not in err
