"""A sweep on a real ``dask.distributed`` cluster gives the same numbers as the local run.

The cluster (`cluster`, tests/integration/conftest.py): a scheduler and two single-threaded worker
processes on loopback.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rotor_rig import cli
from rotor_rig.config import load_config
from rotor_rig.errors import ClusterError
from rotor_rig.sweep_io import load_sweep
from rotor_rig.sweep_runner import run_sweep
from rotor_rig.sweeps import SweepSpec

# A mixed set: continuation both ways and fixed starts, short runs; 4000-4500 rpm crosses the rub onset.
SHORT = {"transient_revs": 30, "recorded_revs": 32, "chaos_revs": 64}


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
