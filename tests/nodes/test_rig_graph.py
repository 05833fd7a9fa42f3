"""The running rig graph: simulator and recorder as separate processes, checked from a test-side node.

Each test runs on its own ROS_DOMAIN_ID with discovery limited to localhost and a temporary ROS_LOG_DIR. The
simulator runs in real time, so the test waits on conditions (never fixed sleeps), a few seconds in all.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip("rclpy")
from rclpy.serialization import deserialize_message  # noqa: E402
from rotor_rig_msgs.msg import ProbeBlock, SpeedCommand, SpeedState, SpeedStatus  # noqa: E402

from nodes import topics  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
N_CHANNELS, N_SAMPLES, FS_HZ = 8, 256, 25_600.0


def _start(module: str, env: dict[str, str], *params: str, log: Path) -> subprocess.Popen:
    args = [sys.executable, "-m", module, "--ros-args"]
    for p in params:
        args += ["-p", p]
    return subprocess.Popen(args, cwd=REPO, env=env, stdout=log.open("w"), stderr=subprocess.STDOUT)


def _stop(proc: subprocess.Popen, timeout_s: float = 10.0) -> int:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


def _spin_until(node, cond, timeout_s: float, what: str, procs=()) -> None:
    deadline = time.monotonic() + timeout_s
    while not cond():
        for p in procs:
            assert p.poll() is None, f"{p.args[2]} exited with {p.returncode} while waiting for {what}"
        assert time.monotonic() < deadline, f"timed out after {timeout_s} s waiting for {what}"
        rclpy.spin_once(node, timeout_sec=0.05)


@pytest.fixture
def ros_env(tmp_path, monkeypatch, ros_domain_id) -> dict[str, str]:
    env = {"ROS_DOMAIN_ID": str(ros_domain_id), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
           "ROS_LOG_DIR": str(tmp_path / "ros_log")}
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    return {**os.environ, **env, "PYTHONPATH": str(REPO)}


def _bag_count(bag_dir: Path, topic: str) -> int:
    """Messages on ``topic`` in the bag as last committed (0 while it is not there or mid-commit)."""
    from rosbags.rosbag2 import Reader

    time.sleep(0.2)  # a poll rate, not a wait for a condition: opening the bag costs the spin loop time
    try:
        with Reader(bag_dir) as reader:
            return sum(c.msgcount for c in reader.connections if c.topic == topic)
    except Exception:  # not yet created, or caught between the MCAP and metadata.yaml of a commit
        return 0


def _gaps(indices: list[int]) -> list[tuple[int, int, int]]:
    """(position, index before, index after) wherever first_sample_index does not advance by one block."""
    d = np.diff(indices)
    return [(int(i), indices[i], indices[i + 1]) for i in np.flatnonzero(d != N_SAMPLES)]


def _contiguous(indices: list[int]) -> bool:
    assert len(indices) > 1 and not _gaps(indices), (len(indices), _gaps(indices)[:5])
    return True


def test_rig_graph(ros_env, tmp_path) -> None:
    bag_dir = tmp_path / "bag"
    procs = [
        _start("nodes.recorder_node", ros_env, f"bag_dir:={bag_dir}", log=tmp_path / "recorder.log"),
        _start("nodes.simulator_node", ros_env, "real_time_factor:=1.0", "start_rpm:=3000.0",
               "stats_period_s:=0.2", log=tmp_path / "simulator.log"),
    ]
    rclpy.init()
    node = rclpy.create_node("rig_graph_test")
    try:
        blocks: list[ProbeBlock] = []
        speeds: list[SpeedState] = []
        statuses: list[SpeedStatus] = []
        # A deep reader queue: a keep-last reader that falls behind drops its oldest blocks (a loaded host).
        deep = rclpy.qos.QoSProfile(depth=2000)
        node.create_subscription(ProbeBlock, topics.PROBES.name, blocks.append, deep)
        node.create_subscription(SpeedState, topics.SPEED.name, speeds.append, topics.SPEED.qos)
        status_qos = rclpy.qos.QoSProfile(depth=10, durability=topics.SPEED_STATUS.qos.durability)
        node.create_subscription(SpeedStatus, topics.SPEED_STATUS.name, statuses.append, status_qos)
        cmd_pub = node.create_publisher(SpeedCommand, topics.SPEED_COMMAND.name, topics.SPEED_COMMAND.qos)

        # Probe blocks: 8 channels x 256 samples at 25.6 kHz, contiguous.
        _spin_until(node, lambda: len(blocks) >= 30, 30.0, "30 probe blocks", procs)
        # The recorder is recording (its bag, committed each second, holds probe blocks) before the
        # commands whose answers the bag must hold.
        _spin_until(node, lambda: _bag_count(bag_dir, topics.PROBES.name) > 0, 15.0,
                    "probe blocks in the recorder's bag", procs)
        b = blocks[-1]
        assert (b.sample_rate_hz, b.samples_per_channel) == (FS_HZ, N_SAMPLES)
        assert len(b.channel_names) == N_CHANNELS and len(b.data) == N_CHANNELS * N_SAMPLES
        assert b.units == "m" and b.header.frame_id == "rig"
        assert np.all(np.isfinite(np.frombuffer(b.data, dtype=np.float64)))
        stamp_ns = b.header.stamp.sec * 10**9 + b.header.stamp.nanosec
        assert stamp_ns == round(b.first_sample_index / FS_HZ * 1e9)
        assert _contiguous([m.first_sample_index for m in blocks])

        # A goto is accepted and the speed moves towards the target.
        _spin_until(node, lambda: cmd_pub.get_subscription_count() > 0, 10.0, "the speed_command subscriber")
        cmd_pub.publish(SpeedCommand(command="goto", target_rpm=3500.0, rate_rpm_per_s=1000.0, id=1))
        _spin_until(node, lambda: any(s.active_id == 1 and s.accepted for s in statuses), 10.0,
                    "the goto accepted", procs)
        _spin_until(node, lambda: speeds and speeds[-1].speed_rpm > 3200.0, 10.0, "speed > 3200 rpm", procs)
        assert speeds[-1].setpoint_rpm <= 3500.0 + 1e-9

        # A target beyond the rig's maximum speed is rejected with a reason naming the field.
        cmd_pub.publish(SpeedCommand(command="goto", target_rpm=1e6, rate_rpm_per_s=1000.0, id=2))
        _spin_until(node, lambda: any(not s.accepted for s in statuses), 10.0, "the rejection", procs)
        rejected = next(s for s in statuses if not s.accepted)
        assert "target_rpm" in rejected.reason and rejected.active_id == 1
        n_seen = len(blocks)
        _spin_until(node, lambda: len(blocks) >= n_seen + 100, 10.0, "100 more probe blocks", procs)
        assert _contiguous([m.first_sample_index for m in blocks])
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        codes = [_stop(p) for p in procs]
    assert codes == [0, 0], [(tmp_path / f).read_text()[-2000:] for f in ("recorder.log", "simulator.log")]

    # The recorder's bag reads back with rosbags; its probe blocks are contiguous.
    from rosbags.rosbag2 import Reader

    with Reader(bag_dir) as reader:
        by_topic = {c.topic: c for c in reader.connections}
        assert {t.name for t in topics.RECORDED} <= set(by_topic)
        assert by_topic[topics.PROBES.name].msgtype == "rotor_rig_msgs/msg/ProbeBlock"
        raw = [data for _, _, data in reader.messages(connections=[by_topic[topics.PROBES.name]])]
        counts = {t: sum(1 for _ in reader.messages(connections=[c])) for t, c in by_topic.items()}
    recorded = [deserialize_message(bytes(d), ProbeBlock) for d in raw]
    assert len(recorded) >= 100
    assert _contiguous([m.first_sample_index for m in recorded])
    assert all(len(m.data) == N_CHANNELS * N_SAMPLES for m in recorded)
    assert counts[topics.SPEED_STATUS.name] >= 2  # the goto's acceptance and the rejection at least
    n = len(recorded)
    for t in (topics.CLOCK, topics.SPEED, topics.SETPOINT, topics.GROUND_TRUTH):
        assert counts[t.name] >= n // 2, (t.name, counts)  # once per chunk (keep last: a loaded host drops)
    assert counts[topics.KEYPHASOR.name] >= n // 4, counts  # once per revolution: 0.5 per chunk at 3000 rpm
    assert counts[topics.STATS.name] >= 1
