"""The running rig: simulator, speed-command node and recorder as separate processes over Fast DDS.

Each test runs on its own ROS_DOMAIN_ID with discovery limited to localhost and a temporary ROS_LOG_DIR. The
simulator runs in real time, so the tests wait on conditions (never fixed sleeps), a few seconds each.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip("rclpy")
from rclpy.serialization import deserialize_message  # noqa: E402
from rotor_rig_msgs.msg import (  # noqa: E402
    ProbeBlock,
    SimStats,
    SpeedCommand,
    SpeedState,
    SpeedStatus,
    SpeedTrajectory,
)
from std_srvs.srv import Trigger  # noqa: E402

from nodes import topics  # noqa: E402
from tests.nodes._graph import (  # noqa: E402
    FS_HZ,
    N_CHANNELS,
    N_SAMPLES,
    call,
    contiguous,
    has_subscriber,
    spin_until,
    start,
    stop,
)

RAMP_RPM_PER_S = 1000.0


def _bag_count(bag_dir, topic: str) -> int:
    """Messages on ``topic`` in the bag as last committed (0 while it is not there or mid-commit)."""
    from rosbags.rosbag2 import Reader

    time.sleep(0.2)  # a poll rate, not a wait for a condition: opening the bag costs the spin loop time
    try:
        with Reader(bag_dir) as reader:
            return sum(c.msgcount for c in reader.connections if c.topic == topic)
    except Exception:  # not yet created, or caught between the MCAP and metadata.yaml of a commit
        return 0


def _read_bag(bag_dir) -> dict[str, list[tuple[int, bytes]]]:
    from rosbags.rosbag2 import Reader

    out: dict[str, list[tuple[int, bytes]]] = {}
    with Reader(bag_dir) as reader:
        for conn, t_ns, data in reader.messages():
            out.setdefault(conn.topic, []).append((t_ns, bytes(data)))
        types = {c.topic: c.msgtype for c in reader.connections}
    assert types[topics.PROBES.name] == "rotor_rig_msgs/msg/ProbeBlock"
    return out


def test_rig_follows_commands_records_and_matches_the_offline_simulation(ros_env, tmp_path) -> None:
    bag_dir = tmp_path / "bag"
    procs = [
        start("nodes.recorder_node", ros_env, f"bag_dir:={bag_dir}", "use_sim_time:=true",
              log=tmp_path / "recorder.log"),
        start("nodes.simulator_node", ros_env, "real_time_factor:=1.0", "stats_period_s:=0.2",
              "start_paused:=true", "await_subscribers:=['rig_recorder']",
              log=tmp_path / "simulator.log"),
        start("nodes.speed_command_node", ros_env, "start_rpm:=3000.0", log=tmp_path / "speed.log"),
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
        node.create_subscription(SpeedState, topics.SPEED.name, speeds.append, deep)
        status_qos = rclpy.qos.QoSProfile(depth=10, durability=topics.SPEED_STATUS.qos.durability)
        node.create_subscription(SpeedStatus, topics.SPEED_STATUS.name, statuses.append, status_qos)
        cmd_pub = node.create_publisher(SpeedCommand, topics.SPEED_COMMAND.name, topics.SPEED_COMMAND.qos)

        # Started paused; resumed once the recorder listens to every topic, so the bag holds the whole run.
        spin_until(node, lambda: all(has_subscriber(node, t.name, "rig_recorder") for t in topics.RECORDED),
                   120.0, "the recorder's subscriptions", procs)  # a cold numba cache: compiling
        resume = node.create_client(Trigger, "/rig/resume")
        resumed = call(node, resume, Trigger.Request(), 120.0, "/rig/resume")
        assert resumed.success, resumed.message

        # Probe blocks: 8 channels x 256 samples at 25.6 kHz, contiguous, from sample 0.
        spin_until(node, lambda: len(blocks) >= 30, 120.0, "30 probe blocks", procs)
        assert blocks[0].first_sample_index == 0
        b = blocks[-1]
        assert (b.sample_rate_hz, b.samples_per_channel) == (FS_HZ, N_SAMPLES)
        assert len(b.channel_names) == N_CHANNELS and len(b.data) == N_CHANNELS * N_SAMPLES
        assert b.units == "m" and b.header.frame_id == "rig"
        assert np.all(np.isfinite(np.frombuffer(b.data, dtype=np.float64)))
        stamp_ns = b.header.stamp.sec * 10**9 + b.header.stamp.nanosec
        assert stamp_ns == round(b.first_sample_index / FS_HZ * 1e9)
        assert contiguous([m.first_sample_index for m in blocks])

        # A run-up ramps the speed as asked: 1000 rpm/s from 3000 to 3600 rpm, then holds there.
        # The recorder has matched the speed node (its latched initial trajectory is in the bag): a command's
        # trajectory replaces that one in the node's depth-1 history, so it must not overtake discovery.
        spin_until(node, lambda: _bag_count(bag_dir, topics.SPEED_TRAJECTORY.name) >= 1, 30.0,
                   "the initial trajectory in the bag", procs)
        # Matched by the speed node itself, not only by the recorder, which records the commands too.
        spin_until(node, lambda: has_subscriber(node, topics.SPEED_COMMAND.name, "rig_speed_command"), 10.0,
                   "the speed node's subscription", procs)
        cmd_pub.publish(SpeedCommand(command="runup", from_rpm=3000.0, to_rpm=3600.0,
                                     rate_rpm_per_s=RAMP_RPM_PER_S, id=1))
        spin_until(node, lambda: any(s.active_id == 1 and s.accepted for s in statuses), 10.0,
                   "the run-up accepted", procs)
        spin_until(node, lambda: speeds[-1].speed_rpm >= 3600.0 - 1e-9 and speeds[-1].mode == "idle", 10.0,
                   "the run-up to end at 3600 rpm", procs)
        t = np.array([s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec for s in speeds])
        rpm = np.array([s.speed_rpm for s in speeds])
        ramp = (rpm > 3010.0) & (rpm < 3590.0)
        assert ramp.sum() >= 40, ramp.sum()  # about 0.6 s of chunks
        assert np.allclose(np.diff(rpm[ramp]) / np.diff(t[ramp]), RAMP_RPM_PER_S, rtol=1e-6)
        assert {s.mode for s in np.asarray(speeds)[ramp]} == {"ramp"}
        assert speeds[-1].setpoint_rpm == pytest.approx(3600.0, abs=1e-9)

        # A target beyond the rig's maximum speed is rejected with a reason naming the field, never applied.
        cmd_pub.publish(SpeedCommand(command="goto", target_rpm=1e6, rate_rpm_per_s=1000.0, id=2))
        spin_until(node, lambda: any(not s.accepted for s in statuses), 10.0, "the rejection", procs)
        rejected = next(s for s in statuses if not s.accepted)
        assert "target_rpm" in rejected.reason and "12000" in rejected.reason
        n_seen = len(speeds)
        spin_until(node, lambda: len(speeds) >= n_seen + 50, 10.0, "50 more speed states", procs)
        assert max(s.speed_rpm for s in speeds[n_seen:]) == pytest.approx(3600.0, abs=1e-9)

        # A coast-down at the default rate (rate 0 → 500 rpm/s), to have a third trajectory in the bag.
        cmd_pub.publish(SpeedCommand(command="goto", target_rpm=3400.0, id=3))
        spin_until(node, lambda: speeds[-1].speed_rpm <= 3400.0 + 1e-9, 10.0, "the goto to 3400 rpm", procs)
        assert contiguous([m.first_sample_index for m in blocks])
        codes = [stop(p) for p in procs[1:]]
        # Blocks the simulator sent just before it stopped may still be on their way to this node: take
        # them all (none for a second) before comparing with the bag, else the bag holds one more.
        seen = [len(blocks), time.monotonic()]

        def drained() -> bool:
            if len(blocks) != seen[0]:
                seen[:] = [len(blocks), time.monotonic()]
            return time.monotonic() - seen[1] >= 1.0

        spin_until(node, drained, 30.0, "the last blocks to arrive", procs[:1])
        # The recorder may lag on a loaded host: it has every block once its bag holds as many as we saw.
        spin_until(node, lambda: _bag_count(bag_dir, topics.PROBES.name) >= len(blocks), 30.0,
                   "the recorder to catch up", procs[:1])
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        codes = [stop(p) for p in procs[1:]] + [stop(procs[0])]
    logs = {f: (tmp_path / f).read_text()[-2000:] for f in ("simulator.log", "speed.log", "recorder.log")}
    assert codes == [0, 0, 0], logs

    bag = _read_bag(bag_dir)
    # Everything the running nodes publish (no diagnostics node here, no fault command sent).
    published = {t.name for t in topics.RECORDED if "diagnostics" not in t.name} - {topics.FAULT_COMMAND.name}
    assert published <= set(bag), sorted(bag)
    recorded = [deserialize_message(d, ProbeBlock) for _, d in bag[topics.PROBES.name]]
    assert len(recorded) == len(blocks) >= 150
    assert recorded[0].first_sample_index == 0
    assert contiguous([m.first_sample_index for m in recorded])
    n = len(recorded)
    for t in (topics.CLOCK, topics.SPEED, topics.GROUND_TRUTH):
        assert len(bag[t.name]) >= n // 2, (t.name, len(bag[t.name]))  # once per chunk (keep last)
    assert len(bag[topics.KEYPHASOR.name]) >= n // 4  # once per revolution: 0.5 per chunk at 3000 rpm
    trajectories = [deserialize_message(d, SpeedTrajectory) for _, d in bag[topics.SPEED_TRAJECTORY.name]]
    assert [tr.command_id for tr in trajectories] == [0, 1, 3]
    # When each took effect (its start_s, or later on a loaded host: then counted as late).
    applied = {}
    for _, d in bag[topics.SPEED.name]:
        s = deserialize_message(d, SpeedState)
        applied.setdefault(s.trajectory_sequence, s.trajectory_applied_s)
    late = sum(applied[tr.sequence] > tr.start_s for tr in trajectories)
    stats = [deserialize_message(d, SimStats) for _, d in bag[topics.STATS.name]]
    assert stats and stats[-1].late_trajectories == late
    assert len(bag[topics.SPEED_STATUS.name]) >= 4  # the start, two acceptances and the rejection at least

    # The library, given the same trajectories, computes the same samples, bit for bit. Like the node it
    # starts on the initial trajectory (which sets the error scale), then takes the later ones before they
    # start.
    from rotor_rig.config import load_config
    from rotor_rig.model import build_model
    from rotor_rig.probes import ProbeSetup
    from rotor_rig.reduced_model import reduce_model
    from rotor_rig.solver.simulator import Simulator
    from rotor_rig.speed import RPM, SpeedProfile

    first, *later = trajectories
    initial = SpeedProfile.from_knots(list(first.t_s), np.asarray(first.speed_rpm) * RPM)
    profile = initial
    for tr in later:
        profile = profile.spliced(applied[tr.sequence], list(tr.t_s), np.asarray(tr.speed_rpm) * RPM)
    cfg = load_config()
    sim = Simulator(reduce_model(build_model(cfg)), initial)
    sim.update_profile(profile)
    setup = ProbeSetup.default(cfg)
    for msg in recorded:
        block = setup.block(sim, sim.advance(0.01))
        assert block.first_sample_index == msg.first_sample_index
        got = np.frombuffer(msg.data, dtype=np.float64).reshape(N_CHANNELS, N_SAMPLES)
        assert np.array_equal(got, block.data), (msg.first_sample_index, np.abs(got - block.data).max())
