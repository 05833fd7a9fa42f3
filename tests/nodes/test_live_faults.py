"""Faults on the running rig: a start schedule, live ``rotor-rig cmd fault`` commands and commands straight on
/rig/fault_command, against simulator, speed node and recorder as separate processes; then the bag, read
without ROS, gives the schedule in force, and the library reproduces every recorded probe block bit for bit.

Each test runs on its own ROS_DOMAIN_ID (`ros_env`); waits are on conditions, never fixed sleeps.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip("rclpy")
from rclpy.serialization import deserialize_message  # noqa: E402
from rotor_rig_msgs.msg import FaultCommand, FaultStatus, GroundTruth, ProbeBlock, SpeedTrajectory  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from nodes import convert, topics  # noqa: E402
from rotor_rig.faults import FaultSchedule, parse_faults  # noqa: E402
from tests.nodes._graph import (  # noqa: E402
    N_CHANNELS,
    N_SAMPLES,
    call,
    has_subscriber,
    spin_until,
    start,
    stop,
    wait_for_line,
)

START_FAULTS = "0.3:stator.offset_x=0.1e-3"
LEAD_S = 0.25


def _rotor_rig(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "rotor_rig", *args], env=env, capture_output=True, text=True,
                          timeout=120)


def test_live_faults_are_answered_recorded_and_reproduced_bit_for_bit(ros_env, tmp_path) -> None:
    bag_dir = tmp_path / "bag"
    procs = [
        start("nodes.recorder_node", ros_env, f"bag_dir:={bag_dir}", "use_sim_time:=true",
              f"faults:={START_FAULTS}", log=tmp_path / "recorder.log"),
        start("nodes.simulator_node", ros_env, "real_time_factor:=1.0", "stats_period_s:=0.2",
              "start_paused:=true", "await_subscribers:=['rig_recorder']", f"faults:={START_FAULTS}",
              f"fault_lead_s:={LEAD_S}", log=tmp_path / "simulator.log"),
        start("nodes.speed_command_node", ros_env, "start_rpm:=3000.0", log=tmp_path / "speed.log"),
    ]
    rclpy.init()
    node = rclpy.create_node("live_faults_test")
    try:
        blocks: list[ProbeBlock] = []
        statuses: list[FaultStatus] = []
        qos = rclpy.qos.QoSProfile
        node.create_subscription(ProbeBlock, topics.PROBES.name, blocks.append, qos(depth=2000))
        node.create_subscription(FaultStatus, topics.FAULT_STATUS.name, statuses.append,
                                 qos(depth=50, durability=topics.FAULT_STATUS.qos.durability))
        pub = node.create_publisher(FaultCommand, topics.FAULT_COMMAND.name, topics.FAULT_COMMAND.qos)
        spin_until(node, lambda: all(has_subscriber(node, t.name, "rig_recorder") for t in topics.RECORDED),
                   120.0, "the recorder's subscriptions", procs)
        clients = {name: node.create_client(Trigger, name) for name in ("/rig/pause", "/rig/resume")}

        def trigger(name: str):
            return call(node, clients[name], Trigger.Request(), 120.0, name)

        assert trigger("/rig/resume").success
        spin_until(node, lambda: len(blocks) >= 20, 120.0, "20 probe blocks", procs)
        # The latched status of the start, something to match on before a command goes out.
        assert statuses and statuses[0].command_id == 0 and statuses[0].accepted

        # From the shell: as soon as possible (a lead ahead of the running simulation).
        res = _rotor_rig(ros_env, "cmd", "fault", "disk2.eccentricity=1.2e-3", "--timeout", "60")
        assert res.returncode == 0 and "fault accepted" in res.stdout, res
        spin_until(node, lambda: any(s.command_id for s in statuses), 30.0, "the answer", procs)
        asap = next(s for s in statuses if s.accepted and s.command_id)
        assert asap.late_s == 0.0 and asap.entry.t_s == asap.requested_s
        # Two refusals, each with its reason (paused meanwhile: a command takes seconds to start up here).
        assert trigger("/rig/pause").success
        res = _rotor_rig(ros_env, "cmd", "fault", "crack.element=3", "--timeout", "60")
        assert res.returncode == 2 and "build-time key" in res.stderr and res.stderr.count("\n") == 1, res
        res = _rotor_rig(ros_env, "cmd", "fault", "rub.clearance=-1e-3", "--timeout", "60")
        assert res.returncode == 2 and "rub.clearance" in res.stderr, res
        spin_until(node, lambda: sum(not s.accepted for s in statuses) == 2, 30.0, "the refusals", procs)
        t_now = convert.stamp_s(statuses[-1].header.stamp)  # the published time, paused
        assert trigger("/rig/resume").success

        # Straight on the topic: a ramp at a time ahead, and one the integrator has passed (late).
        n = len(statuses)
        pub.publish(FaultCommand(key="rub.clearance", value=0.35e-3, ramp_s=0.2, at_s=t_now + 1.0, id=11))
        pub.publish(FaultCommand(key="bearing2.preload_n", value=80.0, at_s=0.05, id=12))
        spin_until(node, lambda: {s.command_id for s in statuses[n:]} >= {11, 12}, 30.0, "the answers", procs)
        ramp = next(s for s in statuses if s.command_id == 11)
        late = next(s for s in statuses if s.command_id == 12)
        assert ramp.accepted and ramp.late_s == 0.0 and ramp.entry.t_s == pytest.approx(t_now + 1.0)
        assert late.accepted and late.late_s > 0 and late.entry.t_s == pytest.approx(0.05 + late.late_s)
        t_end = ramp.entry.t_s + 0.4
        spin_until(node, lambda: blocks[-1].first_sample_index / blocks[-1].sample_rate_hz > t_end, 60.0,
                   "the ramp's end", procs)
        codes = [stop(p) for p in procs[1:]]
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        codes = [stop(p) for p in procs[1:]] + [stop(procs[0])]
    logs = {f: (tmp_path / f).read_text()[-2000:] for f in ("simulator.log", "recorder.log")}
    assert codes == [0, 0, 0], logs

    # The bag, read without ROS: the schedule in force with the applied times, and the start schedule with
    # the machine.
    from rotor_rig.bag.rig import read_machine
    from rotor_rig.recording import read_recording

    rec = read_recording(bag_dir)
    applied = [convert.fault_entry_from_msg(s.entry) for s in (asap, ramp, late)]
    expected = FaultSchedule.of([*parse_faults(START_FAULTS).entries, *applied])
    assert rec.fault_schedule == expected
    assert [r.sequence for r in rec.fault_schedules][-1] == 4  # the start and three accepted commands
    assert parse_faults(read_machine(bag_dir)["faults"]) == parse_faults(START_FAULTS)

    from rosbags.rosbag2 import Reader

    raw: dict[str, list[bytes]] = {}
    with Reader(bag_dir) as reader:
        for conn, _, data in reader.messages():
            raw.setdefault(conn.topic, []).append(bytes(data))
    commands = [deserialize_message(d, FaultCommand) for d in raw[topics.FAULT_COMMAND.name]]
    assert [c.key for c in commands] == ["disk2.eccentricity", "crack.element", "rub.clearance",
                                         "rub.clearance", "bearing2.preload_n"]
    answers = [deserialize_message(d, FaultStatus) for d in raw[topics.FAULT_STATUS.name]]
    assert sum(not a.accepted for a in answers) == 2

    # The ground truth says what is in force: the offset from 0.3 s (a rigid stator sits at its offset),
    # the gap at the end of its ramp.
    truths = [convert.ground_truth_from_msg(deserialize_message(d, GroundTruth))
              for d in raw[topics.GROUND_TRUTH.name]]
    before = [g for g in truths if g.t_s < 0.29]
    after = [g for g in truths if g.t_s > ramp.entry.t_s + 0.21]
    assert before and after
    assert all(g.faults.stator_offset_m == g.faults.stator_xy_m == (0.0, 0.0) for g in before)
    assert all(g.faults.stator_xy_m == (0.1e-3, 0.0) and g.faults.rub_clearance_m == 0.35e-3 for g in after)
    assert after[-1].faults.preloads_n[1] == pytest.approx((80.0, 0.0))

    # The library, given the trajectory and the recorded schedule, computes the same samples, bit for bit.
    from rotor_rig.config import load_config
    from rotor_rig.model import build_model
    from rotor_rig.probes import ProbeSetup
    from rotor_rig.reduced_model import reduce_model
    from rotor_rig.solver.simulator import Simulator
    from rotor_rig.speed import RPM, SpeedProfile

    (first,) = [deserialize_message(d, SpeedTrajectory) for d in raw[topics.SPEED_TRAJECTORY.name]]
    cfg = load_config()
    sim = Simulator(reduce_model(build_model(cfg)),
                    SpeedProfile.from_knots(list(first.t_s), np.asarray(first.speed_rpm) * RPM),
                    params=rec.fault_schedule.parameters_at(cfg, 0.0))
    rec.fault_schedule.apply(sim, cfg)
    setup = ProbeSetup.default(cfg)
    recorded = sorted((deserialize_message(d, ProbeBlock) for d in raw[topics.PROBES.name]),
                      key=lambda b: b.first_sample_index)
    assert recorded[0].first_sample_index == 0 and len(recorded) >= 100
    for msg in recorded:
        block = setup.block(sim, sim.advance(0.01))
        assert block.first_sample_index == msg.first_sample_index
        got = np.frombuffer(msg.data, dtype=np.float64).reshape(N_CHANNELS, N_SAMPLES)
        assert np.array_equal(got, block.data), (msg.first_sample_index, np.abs(got - block.data).max())


def test_run_with_faults_records_them(ros_env, ros_domain_id, tmp_path) -> None:
    """``rotor-rig run --faults``: the summary, the bag's machine and its /rig/fault_schedule have them, and
    the ground truth shows them acting."""
    out = tmp_path / "run"
    faults = "0.2:stator.offset_y=-0.15e-3,0.3:disk1.phase_deg=90"
    res = _rotor_rig(ros_env, "run", "--profile", "hold:3000:0.5", "--rtf", "0", "--out", str(out), "--json",
                     "--faults", faults, "--domain-id", str(ros_domain_id))
    assert res.returncode == 0, res.stderr[-3000:]
    summary = json.loads(res.stdout)
    assert summary["ok"] and parse_faults(summary["faults"]) == parse_faults(faults)
    assert parse_faults(out / "faults.txt") == parse_faults(faults)

    from rotor_rig.bag.rig import read_machine
    from rotor_rig.config import load_config
    from rotor_rig.recording import read_recording

    assert parse_faults(read_machine(out)["faults"]) == parse_faults(faults)
    rec = read_recording(out)
    assert rec.fault_schedule == parse_faults(faults) and len(rec.fault_schedules) == 1

    from rosbags.rosbag2 import Reader

    with Reader(out / "bag") as reader:
        truths = [convert.ground_truth_from_msg(deserialize_message(bytes(d), GroundTruth))
                  for c, _, d in reader.messages() if c.topic == topics.GROUND_TRUTH.name]
    assert len(truths) == 50  # a chunk's truth at its last sample, t = 0.01 k - 1/fs
    assert {g.faults.stator_offset_m for g in truths if g.t_s < 0.2} == {(0.0, 0.0)}
    assert {g.faults.stator_offset_m for g in truths if g.t_s > 0.2} == {(0.0, -0.15e-3)}
    phase0 = np.deg2rad(load_config().disk1.phase_deg)
    assert {g.faults.unbalances[0].phase_rad for g in truths if g.t_s < 0.3} == {phase0}
    assert {g.faults.unbalances[0].phase_rad for g in truths if g.t_s > 0.3} == {np.deg2rad(90.0)}


def test_up_with_faults_and_cmd_fault(ros_env, ros_domain_id, tmp_path) -> None:
    """``rotor-rig up --faults`` starts the simulator on the schedule and records it with the machine;
    ``cmd fault`` against it adds an entry, which the bag's /rig/fault_schedule holds."""
    d = ["--domain-id", str(ros_domain_id)]
    rig_dir = tmp_path / "rig"
    log = tmp_path / "up.log"
    with log.open("w") as f:
        up = subprocess.Popen([sys.executable, "-m", "rotor_rig", "up", "--record", str(rig_dir), "--faults",
                               START_FAULTS, *d], env=ros_env, stdout=f, stderr=subprocess.STDOUT)
    try:
        wait_for_line(log, "rig up on ROS_DOMAIN_ID", up, 120.0)
        res = _rotor_rig(ros_env, "cmd", "fault", "disk1.eccentricity=0.8e-3", "--ramp", "0.5", *d,
                         "--timeout", "60")
        assert res.returncode == 0 and "fault accepted" in res.stdout and "over 0.5 s" in res.stdout, res
    finally:
        code = stop(up, 30.0)
    assert code == 130, log.read_text()[-3000:]
    from rotor_rig.bag.rig import read_machine
    from rotor_rig.recording import read_recording

    assert parse_faults(read_machine(rig_dir)["faults"]) == parse_faults(START_FAULTS)
    schedule = read_recording(rig_dir).fault_schedule
    assert sorted(e.key for e in schedule.entries) == ["disk1.eccentricity", "stator.offset_x"]
    (live,) = [e for e in schedule.entries if e.key == "disk1.eccentricity"]
    assert (live.value, live.ramp_s) == (0.8e-3, 0.5)
