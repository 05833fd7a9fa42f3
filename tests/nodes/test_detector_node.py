"""Bring your own detector node: ``rotor-rig run --node COMMAND`` starts the example 1X-amplitude node
(`examples/amplitude_node.py`) in the rig's graph, the recorder records its ConditionEvents on its own topic
(``--events-topic``), ``rotor-rig score --from-bag`` scores them; the node ends with the rig."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import psutil
import pytest

pytest.importorskip("rclpy")

from rotor_rig.recording import read_recording, recorded_events  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
# Below the rub speed (Disk 2 1X about 0.11 mm at 3000 rpm), then into full annular rub at 3750 rpm
# (0.45-mm gap): the amplitude threshold between the two.
PROFILE = "hold:3000:1.5,ramp:3750:1000,hold:3750:2"
THRESHOLD_M = 2.5e-4
TOPIC = "/amplitude_detector/events"


def _rotor_rig(*args: str, env=None, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rotor_rig", *args], cwd=REPO, env=env, capture_output=True,
                          text=True, timeout=timeout)


def test_a_detector_node_runs_in_the_rig_and_its_recorded_events_are_scored(ros_env, ros_domain_id,
                                                                              tmp_path) -> None:
    run_dir = tmp_path / "run"
    node = (f"{sys.executable} {REPO / 'examples' / 'amplitude_node.py'} --ros-args -p threshold_m:="
            f"{THRESHOLD_M} -p events_topic:={TOPIC}")
    before = {p.pid for p in psutil.process_iter()}
    # In real time, as a detector node runs on a live rig: as fast as possible (--rtf 0) the 4.25 s took
    # 0.8 s on a loaded machine, and the node, still working through its backlog, was stopped with the rig
    # before it reached the rub (its log empty).
    res = _rotor_rig("run", "--profile", PROFILE, "--rtf", "1", "--out", str(run_dir), "--json",
                     "--domain-id", str(ros_domain_id), "--node", node, "--events-topic", TOPIC, env=ros_env)
    assert res.returncode == 0, res.stderr[-3000:]
    summary = json.loads(res.stdout)
    assert summary["exit_codes"]["user_node_1"] == 0, summary["exit_codes"]
    log = (run_dir / "logs" / "user_node_1.log").read_text()
    assert "rub raised at" in log, log[-2000:]
    left = [p for p in psutil.process_iter(["pid", "cmdline"])
            if p.info["pid"] not in before and "amplitude_node.py" in " ".join(p.info["cmdline"] or [])]
    assert not left, left  # ended with the rig

    bag = run_dir / "bag"
    events = recorded_events(bag, TOPIC)
    assert events and {(e.condition, e.probe) for e in events} == {("rub", "disk2")}
    assert read_recording(bag).truth_in_contact.any()
    scored = _rotor_rig("score", str(run_dir), "--from-bag", "--events-topic", TOPIC, "--json", env=ros_env)
    assert scored.returncode == 0, scored.stderr
    rub = json.loads(scored.stdout)["total"]["rub"]
    assert rub["episodes"] >= 1 and rub["detected"] == rub["episodes"], rub
    # The default topic holds no event (no live diagnostics in this run): nothing detected there.
    default = _rotor_rig("score", str(run_dir), "--from-bag", "--json", env=ros_env)
    assert default.returncode == 0, default.stderr
    assert json.loads(default.stdout)["total"]["rub"]["detected"] == 0


def test_bad_detector_options_exit_2_with_one_line(ros_env, ros_domain_id, tmp_path) -> None:
    for extra, flag in ((["--node", "no-such-program-here --x"], "--node"),
                        (["--node", "python 'unclosed"], "--node"),
                        (["--events-topic", "not absolute"], "--events-topic"),
                        (["--events-topic", "/rig/probes"], "--events-topic")):
        res = _rotor_rig("run", "--profile", "hold:2000:1", "--out", str(tmp_path / "r"), "--domain-id",
                         str(ros_domain_id), *extra, env=ros_env, timeout=60)
        assert res.returncode == 2 and res.stderr.count("\n") == 1 and flag in res.stderr, (extra, res.stderr)
        assert not (tmp_path / "r").exists()
    scored = _rotor_rig("score", str(tmp_path), "--events-topic", TOPIC, env=ros_env, timeout=60)
    assert scored.returncode == 2 and "--events-topic" in scored.stderr
