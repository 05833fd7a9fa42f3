"""``rotor-rig run | up | cmd``: the supervised rig as separate processes, each test on its own ROS domain.

The tests wait on conditions (a line in a log, a process exit), never on fixed sleeps beyond polling.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.ros

pytest.importorskip("rclpy")
pytest.importorskip("rotor_rig_msgs")

from rotor_rig.bag.reader import committed_counts  # noqa: E402
from tests.nodes._graph import stop, wait_for_line  # noqa: E402

PROFILE = "hold:2000:0.5,ramp:2600:1000,hold:2600:0.5"  # 1.6 s
FS_HZ = 25_600.0


def _rotor_rig(*args: str) -> list[str]:
    return [sys.executable, "-m", "rotor_rig", *args]


def _run(env: dict[str, str], *args: str, timeout_s: float = 60.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(_rotor_rig(*args), env=env, capture_output=True, text=True, timeout=timeout_s)


def _wait_for_bag(bag_dir: Path, proc: subprocess.Popen, timeout_s: float) -> None:
    """Until the bag's metadata.yaml (rewritten at each 1-s commit) counts probe blocks."""
    deadline = time.monotonic() + timeout_s
    while True:
        if committed_counts(bag_dir).get("/rig/probes", 0) > 0:
            return
        assert proc.poll() is None, f"rotor-rig up exited with {proc.returncode}"
        assert time.monotonic() < deadline, f"no probe blocks in {bag_dir} after {timeout_s} s"
        time.sleep(0.2)  # poll rate


def _read_bag(bag_dir: Path) -> dict[str, list]:
    """Every message of the bag, decoded by rosbags with the bag's own ros2msg schemas."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    out: dict[str, list] = {}
    with AnyReader([bag_dir], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, _, raw in reader.messages():
            out.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
    return out


def test_run_records_the_whole_profile(ros_env, ros_domain_id, tmp_path) -> None:
    out = tmp_path / "run"
    res = _run(ros_env, "run", "--profile", PROFILE, "--rtf", "2", "--out", str(out), "--json",
               "--domain-id", str(ros_domain_id))
    assert res.returncode == 0, res.stderr[-3000:]
    summary = json.loads(res.stdout)
    assert summary["ok"] and summary["probes_contiguous"] and summary["probe_gaps"] == 0
    assert json.loads((out / "summary.json").read_text()) == summary
    assert summary["profile_duration_s"] == pytest.approx(1.6)

    msgs = _read_bag(out / "bag")
    blocks = sorted(msgs["/rig/probes"], key=lambda b: b.first_sample_index)
    idx = np.array([b.first_sample_index for b in blocks])
    n = blocks[0].samples_per_channel
    assert idx[0] == 0 and np.all(np.diff(idx) == n)
    assert (idx[-1] + n) / FS_HZ >= 1.6 - 1e-9  # the whole profile is covered
    assert len(blocks) == summary["probe_blocks"]
    speeds = [m.speed_rpm for m in msgs["/rig/speed"]]
    assert max(speeds) == pytest.approx(2600.0, abs=1.0) and min(speeds) == pytest.approx(2000.0, abs=1.0)


def test_bad_input_exits_2_before_starting(ros_env, tmp_path) -> None:
    for args, key in ((["--profile", "hold:2000:1,ramp:99999:500"], "--profile"), (["--rtf", "-1"], "--rtf"),
                      (["--profile", "hold:2000:1,jump:3000"], "--profile")):
        res = _run(ros_env, "run", "--out", str(tmp_path / "never"), *args, timeout_s=30.0)
        assert res.returncode == 2 and key in res.stderr and len(res.stderr.strip().splitlines()) == 1, res
    assert not (tmp_path / "never").exists()


def test_up_and_cmd(ros_env, ros_domain_id, tmp_path) -> None:
    d = ["--domain-id", str(ros_domain_id)]
    log = tmp_path / "up.log"
    with log.open("w") as f:
        up = subprocess.Popen(_rotor_rig("up", "--record", str(tmp_path / "rig"), "--start-rpm", "2000", *d),
                              env=ros_env, stdout=f, stderr=subprocess.STDOUT)
    try:
        wait_for_line(log, "rig up on ROS_DOMAIN_ID", up, 60.0)
        res = _run(ros_env, "cmd", "goto", "--to", "2500", *d)
        assert res.returncode == 0 and "accepted" in res.stdout, res
        sent = [res]
        res = _run(ros_env, "cmd", "goto", "--to", "99999", *d)
        assert res.returncode == 2 and "target_rpm" in res.stderr, res
        sent.append(res)
        res = _run(ros_env, "cmd", "pause", *d)
        assert res.returncode == 0, res
        res = _run(ros_env, "cmd", "step", "3", *d)
        assert res.returncode == 0 and "stepped 3 chunks" in res.stdout, res
        res = _run(ros_env, "cmd", "resume", *d)
        assert res.returncode == 0 and "resumed" in res.stdout, res
    finally:
        code = stop(up, 30.0)
    assert code == 130, log.read_text()[-3000:]
    msgs = _read_bag(tmp_path / "rig" / "bag")
    assert any(m.accepted and m.setpoint_rpm >= 0 for m in msgs["/rig/speed_status"])
    assert any(not m.accepted and "target_rpm" in m.reason for m in msgs["/rig/speed_status"])
    # When a command is missing, what the commands said (a subscriber that never acknowledged) tells why.
    assert {m.command for m in msgs.get("/rig/speed_command", [])} == {"goto"}, \
        ([r.stderr for r in sent], sorted(msgs), log.read_text()[-2000:])


def test_cmd_without_a_rig_times_out(ros_env, ros_domain_id) -> None:
    res = _run(ros_env, "cmd", "goto", "--to", "2500", "--timeout", "1", "--domain-id", str(ros_domain_id))
    assert res.returncode == 1, res
    assert f"ROS_DOMAIN_ID {ros_domain_id}" in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_a_dying_node_stops_the_rig(ros_env, ros_domain_id, tmp_path) -> None:
    log = tmp_path / "up.log"
    with log.open("w") as f:
        up = subprocess.Popen(_rotor_rig("up", "--record", str(tmp_path / "rig"),
                                         "--domain-id", str(ros_domain_id)),
                              env=ros_env, stdout=f, stderr=subprocess.STDOUT)
    try:
        text = wait_for_line(log, "rig up on ROS_DOMAIN_ID", up, 60.0)
        line = next(ln for ln in text.splitlines() if ln.startswith("rig_simulator pid"))
        pid = int(line.split()[2].rstrip(","))
        _wait_for_bag(tmp_path / "rig" / "bag", up, 30.0)
        os.kill(pid, signal.SIGKILL)
        up.wait(30.0)
    finally:
        stop(up, 30.0)
    out = log.read_text()
    assert up.returncode == 1, out[-3000:]
    assert "rig_simulator was killed by SIGKILL" in out
    msgs = _read_bag(tmp_path / "rig" / "bag")  # closed by the recorder: it reads back
    assert len(msgs["/rig/probes"]) > 0
