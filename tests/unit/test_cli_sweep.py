"""``rotor-rig sweep``: the ``--json`` summary, the written files, the progress bar and the input errors.

The contract (the issue): ``--json`` prints ``{"values": N, "classes": {...}, "rub_values": n, "wall_s":
t}`` (extra keys allowed); the output directory holds a self-describing data file and PNG figures; a
progress bar with an ETA goes to stderr; bad input exits 2 with one line on stderr and no traceback.
"""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from rotor_rig import cli
from rotor_rig.sweep_io import load_sweep

SHORT = ["--transient-revs", "30", "--recorded-revs", "32", "--chaos-revs", "32", "--lyapunov", "never"]


@pytest.fixture(scope="module")
def speed_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, str, str, Path]:
    """One short CLI speed sweep (continuation both ways, one process): exit code, stdout, stderr, DIR."""
    out = tmp_path_factory.mktemp("sweep") / "speed"
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = cli.main(["sweep", "speed", "--start", "2000", "--stop", "2400", "--step", "200", "--out",
                         str(out), "--workers", "1", "--show", "2190,2400", "--json", *SHORT])
    return code, stdout.getvalue(), stderr.getvalue(), out


def test_json_summary_has_the_contract_keys(speed_run) -> None:
    code, out, _, _ = speed_run
    assert code == 0
    summary = json.loads(out)
    assert {"values", "classes", "rub_values", "wall_s"} <= set(summary)
    assert summary["values"] == 3
    assert isinstance(summary["classes"], dict) and sum(summary["classes"].values()) == 6  # up + down
    assert all(isinstance(k, str) and isinstance(v, int) for k, v in summary["classes"].items())
    assert isinstance(summary["rub_values"], int) and 0 <= summary["rub_values"] <= 6
    assert isinstance(summary["wall_s"], float) and summary["wall_s"] > 0


def test_writes_a_self_describing_file_and_figures(speed_run) -> None:
    _, _, _, out = speed_run
    res = load_sweep(out)
    assert [p.direction for p in res.points] == ["up"] * 3 + ["down"] * 3
    assert res.spec.transient_revs == 30 and res.spec.recorded_revs == 32
    meta = json.loads((out / "sweep.json").read_text())
    assert meta["spec"]["initial"] == "continuation" and meta["spec"]["kind"] == "speed"
    # --show picks the nearest values: 2190 -> 2200, 2400 exactly.
    for name in ("bifurcation.png", "state_speed_2200.png", "state_speed_2400.png"):
        path = out / name
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        img = imread(path)
        assert min(img.shape[:2]) >= 300 and float(np.std(img[..., :3])) > 0.02
        assert path.stat().st_size > 10_000


def test_progress_bar_shows_an_eta_on_stderr(speed_run) -> None:
    _, out, err, _ = speed_run
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines and all(line.startswith("speed sweep [") for line in lines)
    assert all("ETA" in line for line in lines)
    assert lines[-1].split("]")[1].split()[0] == "6/6"
    assert "ETA" not in out  # stdout is the JSON alone


def test_plain_summary_without_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = cli.main(["sweep", "gap", "--start", "4e-4", "--stop", "4e-4", "--step", "1e-4", "--initial",
                     "fixed", "--out", str(tmp_path), "--workers", "1", *SHORT])
    out, _ = capsys.readouterr()
    assert code == 0
    assert "1 values, 1 runs" in out and "wrote" in out and "bifurcation.png" in out
    assert load_sweep(tmp_path).points[0].direction == "fixed"


@pytest.mark.parametrize(("argv", "flag"), [
    (["speed", "--start", "1000", "--stop", "2000", "--step", "0"], "--step"),
    (["speed", "--start", "1000", "--stop", "2000", "--step", "-5"], "--step"),
    (["speed", "--start", "2000", "--stop", "1000", "--step", "100"], "--stop"),
    (["torque", "--start", "1", "--stop", "2", "--step", "1"], "kind"),
    (["gap", "--start", "-1e-3", "--stop", "1e-3", "--step", "1e-4"], "--start"),
    (["stiffness", "--start", "1e6", "--stop", "-2e6", "--step", "1e6"], "--stop"),
    (["eccentricity", "--start", "0", "--stop", "-1e-3", "--step", "1e-4"], "--stop"),
    (["speed", "--start", "1000", "--stop", "2000", "--step", "100", "--workers", "0"], "--workers"),
    (["speed", "--start", "1000", "--stop", "2000", "--step", "100", "--scheduler", "foo"], "--scheduler"),
    (["speed", "--start", "1000", "--stop", "2000", "--step", "100", "--scheduler", "tcp://h:x"],
     "--scheduler"),
    (["speed", "--start", "50", "--stop", "2000", "--step", "100"], "--start"),  # below min_speed_rpm
    (["speed", "--start", "1000", "--stop", "20000", "--step", "1000"], "--stop"),  # above max_speed_rpm
    (["gap", "--start", "4e-4", "--stop", "5e-4", "--step", "1e-4", "--speed-rpm", "50"], "--speed-rpm"),
    (["speed", "--start", "1000", "--stop", "2000", "--step", "100", "--recorded-revs", "8"],
     "--recorded-revs"),
    (["speed", "--start", "1000", "--stop", "2000", "--step", "100", "--transient-revs", "-1"],
     "--transient-revs"),
    (["speed", "--start", "1000", "--stop", "2000", "--step", "100", "--rtol", "0"], "--rtol"),
    (["speed", "--start", "1000", "--stop", "2000", "--step", "100", "--show", "abc"], "--show"),
    (["speed", "--start", "1000", "--stop", "2000", "--step", "100", "--connect-timeout", "0"],
     "--connect-timeout"),
    (["speed", "--start", "1000", "--stop", "2000", "--step", "100", "--set", "rub.clearance=-1"],
     "rub.clearance"),
])
def test_bad_input_exits_2_with_one_line(argv: list[str], flag: str, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    code = cli.main(["sweep", *argv, "--out", str(tmp_path / "out")])
    out, err = capsys.readouterr()
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("rotor-rig")
    assert flag in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()  # rejected before any work or output
