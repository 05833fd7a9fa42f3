"""The scheduling surface of faults on the command line: ``--faults`` on ``simulate``, ``run`` and ``up``
(text or a file; a bad entry is one line naming it and what is valid, exit 2, before any work), the
schedule recorded with a ``simulate`` run, and ``cmd fault``'s own checks (before any ROS)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rotor_rig import cli
from rotor_rig.cli.rig.fault_cmd import fault_request
from rotor_rig.config import load_config
from rotor_rig.errors import ConfigError
from rotor_rig.faults import FaultEntry, FaultSchedule, parse_faults
from rotor_rig.simulate import load_npz, run_constant_speed

SIM = ["simulate", "--speed-rpm", "3000", "--duration-s", "0.05", "--transient-revs", "5"]  # 0.1 s transient
STEP = "0.12:disk2.eccentricity=2e-4"  # inside the recording (0.1 to 0.15 s)


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


BAD_FAULTS = [
    ("6:crack.element=3", "crack.element", "build-time key"),
    ("6:stator.mass=2", "stator.mass", "--set"),
    ("6:rub.gap=1e-4", "rub.gap", "not a key a fault schedule can change"),
    ("x:disk2.eccentricity=1e-3", "--faults", "the time T (s) must be a finite number in [0, 1e+06]"),
    ("-1:disk2.eccentricity=1e-3", "--faults", "the time T (s)"),
    ("6:disk2.eccentricity", "--faults", "no 'KEY=VALUE'"),
    ("6:disk2.eccentricity=big", "disk2.eccentricity", "a finite number"),
    ("6:rub.clearance=3e-4/-2", "--faults", "the ramp time RAMP_S (s)"),
    ("6:rub.clearance=-1e-3", "rub.clearance", "rub.clearance = -0.001"),
    ("6:stator.offset_x=0.01", "stator.offset_x", "0.005"),
    ("1:disk2.eccentricity=1e-3,2:bearing1.preload_n=-5", "bearing1.preload_n", ""),
    ("no_such_file.txt", "--faults", "an existing fault file, or entries"),
]
COMMANDS = {"simulate": SIM, "run": ["run", "--profile", "hold:3000:1"], "up": ["up", "--no-record"]}


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize(("faults", "key", "valid"), BAD_FAULTS, ids=[b[0] for b in BAD_FAULTS])
def test_bad_faults_exit_2_with_one_line(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                         monkeypatch: pytest.MonkeyPatch, command: str, faults: str, key: str,
                                         valid: str) -> None:
    monkeypatch.chdir(tmp_path)  # nothing may be written (no run directory, no recording)
    code, out, err = run(capsys, *COMMANDS[command], f"--faults={faults}")  # "-1:..." is no option
    assert code == 2, (out, err)
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert key in err and valid in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_a_bad_line_of_a_fault_file_is_named_with_its_line(capsys: pytest.CaptureFixture[str],
                                                           tmp_path: Path) -> None:
    file = tmp_path / "faults.txt"
    file.write_text("# a blade loss, then the gap closes\n0.12:disk2.eccentricity=2e-4\n"
                    "0.13:rub.clearance=3e-4/0.5, 0.14:crack.angle_deg=10\n")
    code, _, err = run(capsys, *SIM, "--faults", str(file))
    assert code == 2 and err.count("\n") == 1
    assert "crack.angle_deg" in err and "build-time" in err


def test_simulate_runs_and_records_the_schedule(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    file = tmp_path / "faults.txt"
    file.write_text(f"# the step, then a ramp\n{STEP}\n0.13:rub.clearance=0.4e-3/0.01  # comment\n")
    npz = tmp_path / "run.npz"
    code, out, err = run(capsys, *SIM, "--faults", str(file), "--out", str(npz), "--json")
    assert code == 0, err
    summary = json.loads(out)
    assert summary["faults"] == [
        {"t_s": 0.12, "key": "disk2.eccentricity", "value": 2e-4, "ramp_s": 0.0},
        {"t_s": 0.13, "key": "rub.clearance", "value": 0.4e-3, "ramp_s": 0.01}]
    expected = parse_faults(file)
    with np.load(npz, allow_pickle=False) as data:
        assert parse_faults(str(data["faults"])) == expected  # the text form, read back
    back = load_npz(npz)
    assert back.faults == expected and back.summary == summary

    # The library run with the same schedule gives the same samples; without it they differ.
    cfg = load_config()
    lib = run_constant_speed(cfg, 3000.0, 0.05, 5, faults=expected)
    np.testing.assert_array_equal(lib.disk2_x_m, back.disk2_x_m)
    plain = run_constant_speed(cfg, 3000.0, 0.05, 5)
    assert not np.array_equal(plain.disk2_x_m, back.disk2_x_m)
    before = back.t_s < 0.12
    np.testing.assert_array_equal(plain.disk2_x_m[before], back.disk2_x_m[before])  # the step acts at 0.12


def test_simulate_prints_the_schedule_and_takes_repeated_faults(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, *SIM, "--faults", STEP, "--faults", "0.14:rub.clearance=0.4e-3/0.005")
    assert code == 0, err
    assert "fault at t = 0.12 s (from the start, transient included): disk2.eccentricity = 0.0002" in out
    assert "rub.clearance = 0.0004 over 0.005 s" in out
    code, out, err = run(capsys, *SIM)
    assert code == 0 and "fault at" not in out


def test_the_run_summary_and_machine_of_a_rig_run_get_the_schedule_text() -> None:
    """What ``run`` / ``up`` write to ``faults.txt`` and record: entries that read back exactly."""
    from rotor_rig.bag.rig import machine_record
    from rotor_rig.cli.rig.options import write_faults

    schedule = FaultSchedule.of([FaultEntry(6.0, "disk2.eccentricity", 1.0e-3),
                                 FaultEntry(10.0, "rub.clearance", 0.1 + 0.2, 5.0)])
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(write_faults(Path(tmp), schedule))
        assert path.name == "faults.txt" and path.is_absolute()
        assert path.read_text().splitlines() == [e.text() for e in schedule.entries]
        assert parse_faults(path) == schedule
        machine = machine_record(load_config(), faults=path.read_text())
    assert parse_faults(machine["faults"]) == schedule
    assert machine_record(load_config())["faults"] == ""


@pytest.mark.parametrize(("argv", "key", "valid"), [
    (["foo"], "KEY=VALUE", "a fault 'KEY=VALUE'"),
    (["=1"], "KEY=VALUE", "a fault 'KEY=VALUE'"),
    (["disk2.eccentricity=abc"], "disk2.eccentricity", "a finite number"),
    (["disk2.eccentricity=nan"], "disk2.eccentricity", "a finite number"),
    (["rub.enabled=false"], "rub.enabled", "a finite number"),
    (["rub.clearance=3e-4", "--ramp", "-1"], "--ramp", "a ramp time >= 0 s"),
    (["rub.clearance=3e-4", "--at", "inf"], "--at", "a simulation time"),
    (["rub.clearance=3e-4", "--timeout", "0"], "--timeout", "a time > 0"),
    (["rub.clearance=3e-4", "--domain-id", "500"], "--domain-id", "a ROS domain id"),
])
def test_cmd_fault_checks_its_form_before_any_ros(capsys: pytest.CaptureFixture[str], argv: list[str],
                                                  key: str, valid: str) -> None:
    code, _, err = run(capsys, "cmd", "fault", *argv)
    assert code == 2 and err.count("\n") == 1 and key in err and valid in err, err


def test_cmd_fault_request_from_its_arguments() -> None:
    r = fault_request("rub.clearance=0.3e-3", 5.0, 0.0, 17)
    assert (r.key, r.value, r.ramp_s, r.at_s, r.id) == ("rub.clearance", 0.3e-3, 5.0, 0.0, 17)
    assert fault_request("disk1.phase_deg=90", 0.0, 12.5).value == 90.0  # an int is a number too
    # The key and its range are the simulator's to check (against the rig's configuration).
    assert fault_request("crack.element=3", 0.0, 0.0).key == "crack.element"
    with pytest.raises(ConfigError):
        fault_request("crack.element", 0.0, 0.0)
