"""Tests of the ``rotor-rig`` command line: output contracts, written files and exit codes.

Most tests call ``rotor_rig.cli.main`` in-process; a few run the installed console script (and
``python -m rotor_rig.cli``) in a subprocess to check what a user's shell sees.
"""

from __future__ import annotations

import datetime
import importlib.metadata
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import types
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

import rotor_rig
from rotor_rig import cli
from rotor_rig.cli import _common, analysis
from rotor_rig.simulate import ARRAY_FIELDS, load_npz

SHORT_RUN = ["--speed-rpm", "5200", "--duration-s", "0.2", "--transient-revs", "20"]
SIM = ["simulate", "--speed-rpm", "3000", "--duration-s", "0.05", "--transient-revs", "5"]  # issue 10's base
SUMMARY_KEYS = {"max_disk2_radius_m", "contact_fraction", "max_eccentricity_ratio", "spectral_lines", "rtf",
                "speed_rpm", "duration_s", "transient_revs", "poincare_points", "steps", "rejected_steps"}
RUN_FIGURES = ("orbit.png", "poincare.png", "spectrum.png", "overview.png")
WHIRLS = {"forward", "backward", "mixed", "torsional"}


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def console_script() -> list[str]:
    """The installed ``rotor-rig`` entry point beside this interpreter (or on PATH)."""
    exe = Path(sys.executable).with_name("rotor-rig")
    found = str(exe) if exe.is_file() else shutil.which("rotor-rig")
    if found is None:
        pytest.skip("the rotor-rig console script is not installed (pip install -e .)")
    return [found]


def assert_png(path: Path, min_px: int = 300) -> None:
    """A real image, not an empty canvas: PNG signature, a sensible size and more than one colour."""
    assert path.is_file(), path
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = imread(path)
    assert img.shape[0] >= min_px and img.shape[1] >= min_px
    assert float(np.std(img[..., :3])) > 0.02
    assert path.stat().st_size > 10_000


# ----------------------------------------------------------------------------------------------------------
# Version and help


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "--version")
    assert code == 0
    assert out.strip() == f"rotor-rig {rotor_rig.__version__}"


def test_version_matches_the_package_metadata() -> None:
    assert rotor_rig.__version__ == importlib.metadata.version("rotor-rig")


def test_help_lists_every_command(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "--help")
    assert code == 0
    for command in ("modes", "campbell", "critical", "simulate", "run-default", "bench"):
        assert command in out


def test_scenarios_takes_no_config_and_score_says_what_its_config_does(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    # The suite defines its own machine: --config/--set are refused, not silently ignored.
    code, out, err = run(capsys, "scenarios", "--list", "--set", "rub.clearance=0.5e-3")
    assert code == 2 and out == "" and err.count("\n") == 1 and "--set" in err
    code, out, _ = run(capsys, "scenarios", "--help")
    assert code == 0 and "--config" not in out.split("options:")[1] and "no --config or --set" in out
    # score honours them, on top of each bag's recorded configuration, and says so.
    code, out, _ = run(capsys, "score", "--help")
    assert code == 0 and "--config" in out and "recorded in its bag" in " ".join(out.split())


# ----------------------------------------------------------------------------------------------------------
# Linear analysis


def test_modes_json_contract(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "modes", "--speed-rpm", "5200", "--json", "--max-hz", "500")
    assert code == 0, err
    data = json.loads(out)
    assert set(data) == {"speed_rpm", "modes"}
    assert data["speed_rpm"] == 5200.0
    freqs = [m["frequency_hz"] for m in data["modes"]]
    assert freqs == sorted(freqs) and 0 < freqs[0] and freqs[-1] <= 500
    for m in data["modes"]:
        assert set(m) == {"frequency_hz", "damping_ratio", "whirl"}
        assert m["whirl"] in WHIRLS
    assert {m["whirl"] for m in data["modes"]} >= {"forward", "backward", "torsional"}


def test_modes_table(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "modes", "--speed-rpm", "5200", "--max-hz", "100")
    assert code == 0
    assert "frequency [Hz]" in out and "forward" in out


def test_linear_bearings_have_modes_at_standstill(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "modes", "--speed-rpm", "0", "--json", "--set", "bearing.model=linear")
    assert code == 0, err
    assert json.loads(out)["modes"]


def test_critical_json_contract(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "critical", "--json", "--speed-range-rpm", "3000", "4200")
    assert code == 0, err
    data = json.loads(out)
    assert {"critical_speeds", "unbalance_peaks"} <= set(data)
    speeds = [c["speed_rpm"] for c in data["critical_speeds"]]
    assert speeds == sorted(speeds) and all(3000 <= s <= 4200 for s in speeds)
    for c in data["critical_speeds"]:
        assert {"speed_rpm", "frequency_hz", "mode", "whirl"} <= set(c)
        assert c["frequency_hz"] == pytest.approx(c["speed_rpm"] / 60.0, rel=1e-6)  # a 1X crossing
    peaks = data["unbalance_peaks"]
    for p in peaks:
        assert set(p) == {"node", "speed_rpm", "amplitude_m"}
        assert p["speed_rpm"] % 10 == 0  # on the 10-rpm grid
    # MODEL.md §15.4: Disk 1 (node 8) peaks at 3520 rpm on the linearised oil film.
    assert [p["speed_rpm"] for p in peaks if p["node"] == 8] == [3520.0]


def test_campbell_writes_the_diagram(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    png = tmp_path / "sub" / "campbell.png"
    code, out, err = run(capsys, "campbell", "--out", str(png), "--speed-range-rpm", "2000", "4000",
                         "--points", "6", "--n-modes", "10", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["out"] == str(png)
    assert len(data["speed_rpm"]) == 6
    assert np.shape(data["frequency_hz"]) == (6, 10)
    assert "critical_speeds" in data
    assert_png(png)


# ----------------------------------------------------------------------------------------------------------
# Simulation


def test_simulate_writes_npz_and_figures(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    npz, figs = tmp_path / "run.npz", tmp_path / "figs"
    code, out, err = run(capsys, "simulate", *SHORT_RUN, "--out", str(npz), "--figures", str(figs), "--json")
    assert code == 0, err
    summary = json.loads(out)
    assert SUMMARY_KEYS <= set(summary)
    assert summary["speed_rpm"] == 5200.0 and summary["transient_revs"] == 20
    assert summary["duration_s"] == pytest.approx(0.2)
    assert summary["poincare_points"] in (17, 18)  # 0.2 s at 86.7 rev/s
    assert len(summary["max_eccentricity_ratio"]) == 2
    assert all(0 < e < 1 for e in summary["max_eccentricity_ratio"])
    lines = summary["spectral_lines"]
    assert lines[0]["order"] == pytest.approx(1.0, abs=0.01)  # unbalance response: 1X dominates
    amplitudes = [d["amplitude_m"] for d in lines]
    assert amplitudes == sorted(amplitudes, reverse=True)
    assert 0 < summary["max_disk2_radius_m"] < 1e-3
    assert 0 <= summary["contact_fraction"] <= 1
    assert summary["rtf"] > 0

    with np.load(npz, allow_pickle=False) as data:  # readable without pickle
        n = len(data["t_s"])
        assert n == 5120  # 0.2 s at solver.probe_rate_hz = 25.6 kHz
        for key in ARRAY_FIELDS:
            assert len(data[key]) == (summary["poincare_points"] if key.startswith("poincare") else n), key
        assert data["bearing_x_m"].shape == (n, 2)
        assert json.loads(str(data["summary_json"])) == summary
        assert json.loads(str(data["config_json"]))["rub"]["clearance"] == 0.45e-3
        assert str(data["rotor_rig_version"]) == rotor_rig.__version__
    back = load_npz(npz)
    assert back.summary == summary
    assert not back.disk2_x_m.flags.writeable

    for name in RUN_FIGURES:
        assert_png(figs / name)


def test_simulate_text_output(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, out, err = run(capsys, "simulate", *SHORT_RUN, "--fs-hz", "5000", "--out", str(tmp_path / "r.npz"))
    assert code == 0, err
    assert "Poincaré points" in out and "max radius" in out and "1X" in out
    assert f"wrote {tmp_path / 'r.npz'}" in out
    assert len(np.load(tmp_path / "r.npz")["t_s"]) == 1000


def test_run_default_writes_a_recording(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    t0 = time.perf_counter()
    code, out, err = run(capsys, "run-default", "--out", str(tmp_path), "--json")
    assert code == 0, err
    assert time.perf_counter() - t0 < 30.0
    report = json.loads(out)
    (run_dir,) = tmp_path.iterdir()
    assert report["out_dir"] == str(run_dir)
    assert len(run_dir.name) == len("20250101-120000")
    for name in ("run.npz", "summary.json", "config.toml"):
        assert (run_dir / name).is_file()
    for name in RUN_FIGURES:
        assert_png(run_dir / name)
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary == report["summary"]
    assert summary["speed_rpm"] == 5200.0 and summary["transient_revs"] == 200
    assert summary["poincare_points"] >= 100  # MODEL.md §12.1: 100-200 recorded revolutions
    # MODEL.md §15.6 (nominal model): P1 at 5200 rpm, max Disk-2 radius 0.318 mm, no rub.
    assert summary["max_disk2_radius_m"] == pytest.approx(0.318e-3, rel=0.05)
    assert summary["contact_fraction"] == 0.0


def test_run_directories_never_collide(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Two runs started in the same second get distinct directories.
    fixed = datetime.datetime(2025, 3, 1, 12, 30, 5)
    clock = types.SimpleNamespace(datetime=types.SimpleNamespace(now=lambda: fixed))
    monkeypatch.setattr(_common, "_dt", clock)
    first, second = _common.new_run_dir(tmp_path / "rec"), _common.new_run_dir(tmp_path / "rec")
    assert (first.name, second.name) == ("20250301-123005", "20250301-123005-2")
    assert first.is_dir() and second.is_dir()


# ----------------------------------------------------------------------------------------------------------
# Bad input: exit 2, one line on stderr naming the key and what is valid


@pytest.mark.parametrize(
    ("argv", "key", "valid"),
    [
        (["modes", "--speed-rpm", "5200", "--set", "bearing.clearance=0"], "bearing.clearance",
         "[1e-06, 0.01]"),
        (["modes", "--speed-rpm", "5200", "--set", "rub.clearance=-1e-3"], "rub.clearance", "> 0"),
        (["modes", "--speed-rpm", "5200", "--set", "disk1.node=16"], "disk1.node", "1..15"),
        (["modes", "--speed-rpm", "5200", "--set", "bearing.nodes=[0,13]"], "bearing.nodes", "1..15"),
        # One range per command, the one it accepts, whichever side the speed misses (issue 10 item 15).
        (["modes", "--speed-rpm", "-100"], "--speed-rpm", "(0, 12000]"),
        (["modes", "--speed-rpm", "0"], "--speed-rpm", "(0, 12000]"),
        (["modes", "--speed-rpm", "12001"], "--speed-rpm", "(0, 12000]"),
        (["simulate", "--speed-rpm", "-5200"], "--speed-rpm", "[100, 12000]"),
        (["simulate", "--speed-rpm", "-100"], "--speed-rpm", "[100, 12000]"),
        (["simulate", "--speed-rpm", "0"], "--speed-rpm", "[100, 12000]"),
        (["simulate", "--speed-rpm", "50"], "--speed-rpm", "[100, 12000]"),
        (["simulate", "--speed-rpm", "12001"], "--speed-rpm", "[100, 12000]"),
        (["sweep", "speed", "--start", "0", "--stop", "3000", "--step", "100", "--out", "s"], "--start",
         "[100, 12000]"),
        (["simulate", "--speed-rpm", "-1", "--set", "bearing.model=linear"], "--speed-rpm", "[0, 12000]"),
        (["simulate", "--speed-rpm", "5200", "--set", "rub.stiffnes=1e7"], "rub.stiffnes", "known keys"),
        (["simulate", "--speed-rpm", "5200", "--set", "rotor.speed=1"], "rotor", "known sections"),
        (["simulate", "--speed-rpm", "5200", "--set", "rub.stiffness=stiff"], "rub.stiffness", "number"),
        (["simulate", "--speed-rpm", "5200", "--set", "disk2.node=14.5"], "disk2.node", "integer"),
        (["simulate", "--speed-rpm", "5200", "--set", "rub.enabled=1"], "rub.enabled", "true or false"),
        (["simulate", "--speed-rpm", "5200", "--set", "rub"], "override", "section.key=value"),
        (["simulate", "--speed-rpm", "5200", "--duration-s", "nan"], "--duration-s", "finite number > 0"),
        (["simulate", "--speed-rpm", "5200", "--duration-s", "inf"], "--duration-s", "finite number > 0"),
        (["simulate", "--speed-rpm", "5200", "--duration-s", "-1"], "--duration-s", "finite number > 0"),
        (["simulate", "--speed-rpm", "5200", "--transient-revs", "-3"], "--transient-revs", ">= 0"),
        (["simulate", "--speed-rpm", "5200", "--fs-hz", "0"], "--fs-hz", "[100, 1e+06] (Hz)"),
        (["simulate", "--speed-rpm", "fast"], "--speed-rpm", "invalid float value"),
        (["simulate", "--speed-rpm", "5200", "--config", "/nonexistent/rig.toml"], "--config", "TOML file"),
        (["critical", "--speed-range-rpm", "4000", "3000"], "--speed-range-rpm", "LO < HI"),
        (["campbell", "--out", "x.png", "--speed-range-rpm", "0", "3000"], "--speed-range-rpm", "LO > 0"),
        (["bench", "--set", "rub.clearance=0"], "rub.clearance", "> 0"),
        (["simulate"], "--speed-rpm", "required"),
        (["no-such-command"], "COMMAND", "choose from"),
        # Issue 10 item 11: rates bounded, memory estimated up front, force-law errors as ConfigErrors.
        ([*SIM, "--set", "solver.probe_rate_hz=1e9"], "solver.probe_rate_hz", "[100, 1e+06] (Hz)"),
        ([*SIM, "--fs-hz", "1e12"], "--fs-hz", "[100, 1e+06] (Hz)"),
        ([*SIM, "--fs-hz", "1e6", "--duration-s", "1e4"], "--duration-s", "TiB, more than the"),
        ([*SIM, "--duration-s", "1e-9"], "--duration-s", "at least one sample period, 1/--fs-hz = 3.91e-05"),
        ([*SIM, "--fs-hz", "100", "--duration-s", "0.004"], "--duration-s", "1/--fs-hz = 0.01 s"),
        ([*SIM, "--set", "gravity.g=1e300"], "gravity.g", "[0, 100] (m/s^2)"),
        ([*SIM, "--set", "shaft.density=1e308"], "shaft.density", "(0, 100000] (kg/m^3)"),
        ([*SIM, "--set", "disk1.mass=1e308"], "disk1.mass", "(0, 10000] (kg)"),
        ([*SIM, "--set", "bearing.clearance=1e-300"], "bearing.clearance", "[1e-06, 0.01] (m)"),
        ([*SIM, "--set", "bearing.viscosity=1e300"], "bearing.viscosity", "(0, 10] (Pa s)"),
        ([*SIM, "--set", "bearing.viscosity=1e-30"], "bearing.viscosity",
         "a film that carries the static load"),
        (["modes", "--speed-rpm", "3000", "--set", "bearing.viscosity=1e-30"], "bearing.viscosity",
         "a film that carries the static load"),
        ([*SIM, "--set", "bearing.nodes=[1,2]"], "bearing.nodes", "carry the rotor from below"),
        # Item 12: what cannot finish is refused before it starts, naming the flag, estimate and limit.
        ([*SIM, "--set", "solver.steps_per_rev_min=100000000"], "solver.steps_per_rev_min", "8..4096"),
        ([*SIM, "--duration-s", "1e9"], "--duration-s", "1.6e+12 solver steps, more than the limit of 1e+08"),
        ([*SIM, "--transient-revs", "1000000000000"], "--transient-revs",
         "3.2e+13 solver steps, more than the limit of 1e+08"),
        ([*SIM[:2], "5200", *SIM[3:], "--set", "rub.clearance=1e-9", "--set", "rub.stiffness=1e15"],
         "rub.stiffness", "(0, 1e+12] (N/m^1.5)"),
        ([*SIM[:2], "0", *SIM[3:], "--set", "bearing.model=linear"], "--transient-revs",
         "at --speed-rpm = 0"),
        (["sweep", "speed", "--start", "3000", "--stop", "3100", "--step", "50", "--out", "s",
          "--transient-revs", "1000000000000"], "--transient-revs", "3.2e+13 solver steps"),
        (["sweep", "speed", "--start", "3000", "--stop", "3100", "--step", "50", "--out", "s",
          "--chaos-revs", "100000000"], "--chaos-revs", "3.2e+09 solver steps"),
        (["sweep", "speed", "--start", "3000", "--stop", "3100", "--step", "50", "--out", "s", "--workers",
          "2", "--transient-revs", "3000000"], "--transient-revs", "in 2 processes need about 223 GiB"),
        # Item 14: every output path checked before any work, naming the flag.
        ([*SIM, "--out", "/dev/null/x.npz"], "--out", "(/dev/null is not a directory)"),
        ([*SIM, "--out", "."], "--out", "a file path, not an existing directory"),
        ([*SIM, "--out", "/dev/null"], "--out", "a regular file path"),
        ([*SIM, "--figures", "/dev/null/figs"], "--figures", "(/dev/null is not a directory)"),
        (["campbell", "--out", "/dev/null/x.png"], "--out", "(/dev/null is not a directory)"),
        (["campbell", "--out", "x.png", "--points", "1000000"], "--points", "an integer in 2..2000"),
        (["campbell", "--out", "x.png", "--points", "1"], "--points", "an integer in 2..2000"),
        (["run-default", "--out", "/dev/null/rd"], "--out", "(/dev/null is not a directory)"),
        (["sweep", "speed", "--start", "3000", "--stop", "3100", "--step", "50", "--out", "/dev/null/s"],
         "--out", "(/dev/null is not a directory)"),
        (["reproduce", "--out", "/dev/null/r"], "--out", "(/dev/null is not a directory)"),
        (["scenarios", "--out", "/dev/null/s"], "--out", "(/dev/null is not a directory)"),
        (["run", "--out", "/dev/null/x"], "--out", "(/dev/null is not a directory)"),
        (["up", "--record", "/dev/null/x"], "--record", "(/dev/null is not a directory)"),
        (["up", "--no-record", "--view-rrd", "/dev/null/x.rrd"], "--view-rrd",
         "(/dev/null is not a directory)"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                         monkeypatch: pytest.MonkeyPatch, argv: list[str], key: str,
                                         valid: str) -> None:
    monkeypatch.chdir(tmp_path)  # nothing may be written, but if it were, not into the checkout
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert key in err and valid in err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_bad_config_file_exits_2(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    cfg = tmp_path / "rig.toml"
    cfg.write_text("[rub]\nclearance = 0.0\n")
    code, _, err = run(capsys, "modes", "--speed-rpm", "5200", "--config", str(cfg))
    assert code == 2 and err.count("\n") == 1 and "rub.clearance" in err


def test_config_file_and_overrides_apply_in_order(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    cfg = tmp_path / "rig.toml"
    cfg.write_text("[bearing]\nmodel = 'linear'\n")
    code, out, err = run(capsys, "modes", "--speed-rpm", "0", "--json", "--config", str(cfg))
    assert code == 0, err  # the linear supports need no speed
    code, _, err = run(capsys, "modes", "--speed-rpm", "0", "--config", str(cfg),
                       "--set", "bearing.model=capone")
    assert code == 2 and "--speed-rpm" in err


# ----------------------------------------------------------------------------------------------------------
# Other failures: divergence 3, library errors 1, Ctrl-C 130


def test_divergence_exits_3_with_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    # A guard below the journals' running eccentricity (about 0.8 at 5200 rpm) trips at once.
    code, _, err = run(capsys, "simulate", *SHORT_RUN, "--set", "solver.divergence_eps=0.5")
    assert code == 3
    assert err.count("\n") == 1 and "diverged at t = " in err and "eccentricity" in err


def test_collapsed_step_exits_3_with_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    """Issue 10 item 12: k_r = 1e12 against a 1-µm gap crawled for minutes with no output; now the step
    collapse is a divergence with its time, reported at once."""
    t0 = time.perf_counter()
    code, _, err = run(capsys, *SIM[:2], "5200", *SIM[3:], "--set", "rub.clearance=1e-6",
                       "--set", "rub.stiffness=1e12")
    assert code == 3 and time.perf_counter() - t0 < 30.0
    assert err.count("\n") == 1 and "diverged at t = 0.00" in err and "step size collapsed" in err


def test_missing_benchmark_exits_1(capsys: pytest.CaptureFixture[str],
                                   monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "bench.solver_rtf", None)  # makes the import fail
    code, _, err = run(capsys, "bench", "--quick")
    assert code == 1
    assert err.count("\n") == 1 and "bench/solver_rtf.py is not importable" in err


def test_bench_dispatches_flags(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[list[str]] = []
    fake = types.ModuleType("bench.solver_rtf")
    fake.main = lambda argv: seen.append(list(argv)) or 0  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "bench.solver_rtf", fake)
    assert run(capsys, "bench", "--json", "--quick")[0] == 0
    assert run(capsys, "bench")[0] == 0
    assert run(capsys, "bench", "--quick", "--set", "rub.stiffness=2e7")[0] == 0
    assert seen == [["--json", "--quick"], [], ["--quick", "--set", "rub.stiffness=2e7"]]


def test_keyboard_interrupt_exits_130(capsys: pytest.CaptureFixture[str],
                                      monkeypatch: pytest.MonkeyPatch) -> None:
    def interrupted(*_: object) -> int:
        raise KeyboardInterrupt

    monkeypatch.setattr(analysis, "list_modes", interrupted)
    code, _, err = run(capsys, "modes", "--speed-rpm", "5200")
    assert code == 130
    assert err.count("\n") == 1 and "Traceback" not in err


# ----------------------------------------------------------------------------------------------------------
# The real console script


def test_console_script_json(tmp_path: Path) -> None:
    proc = subprocess.run([*console_script(), "modes", "--speed-rpm", "5200", "--json"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["speed_rpm"] == 5200.0


def test_console_script_bad_input(tmp_path: Path) -> None:
    argv = [*console_script(), "simulate", "--speed-rpm", "5200", "--set", "bearing.clearance=0"]
    proc = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "bearing.clearance" in proc.stderr and "[1e-06" in proc.stderr
    assert proc.stdout == ""


def test_python_m_runs_the_cli(tmp_path: Path) -> None:
    for module in ("rotor_rig.cli", "rotor_rig"):
        proc = subprocess.run([sys.executable, "-m", module, "--version"], cwd=tmp_path, capture_output=True,
                              text=True, timeout=60)
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.strip() == f"rotor-rig {rotor_rig.__version__}"


@pytest.mark.skipif(os.name != "posix", reason="SIGINT delivery to a child process")
def test_ctrl_c_exits_130_without_traceback(tmp_path: Path) -> None:
    # 600 s at a low output rate (little memory) would take over 10 s of wall time; the run advances in
    # short kernel calls, so the interrupt lands within a fraction of a second.
    argv = [*console_script(), "simulate", "--speed-rpm", "5200", "--duration-s", "600",
            "--transient-revs", "0", "--fs-hz", "200", "--out", "run.npz"]
    # A test run in a background job inherits SIGINT ignored (POSIX, for asynchronous lists); restore the
    # default in the child so that Python installs its KeyboardInterrupt handler as it would in a terminal.
    proc = subprocess.Popen(argv, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(2.0)  # past the interpreter start-up, into main()
    sent = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, (out, err)
    assert "Traceback" not in err and err.count("\n") == 1
    assert time.perf_counter() - sent < 5.0
    assert not (tmp_path / "run.npz").exists()
