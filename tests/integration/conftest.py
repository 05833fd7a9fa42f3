"""The Dask cluster of the integration tests: a real scheduler and worker processes.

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

START_TIMEOUT_S = 90.0  # a cold worker imports numpy, scipy and numba; 2 cores, CI noise
STOP_TIMEOUT_S = 10.0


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
