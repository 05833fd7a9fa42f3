"""The diagnostics node on the running rig: a run-up into rub at Disk 2, diagnosed live and from the bag.

Simulator, speed node, diagnostics node and recorder run as processes on a domain of their own. The run-up
``hold:3000:0.3,ramp:3800:1000`` (default configuration) brings Disk 2 onto the 0.45 mm stator at about
0.7 s (tests/unit/test_diagnostics_monitor.py). The node must report it on /rig/diagnostics/events and as an
ERROR status on /diagnostics; ``rotor-rig diagnose BAG --json`` must find the same events in the recording
as the node published live.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from rotor_rig_msgs.msg import ConditionEvent, RevolutionFeatures  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from nodes import topics  # noqa: E402
from nodes.diagnostics_node import HOLD_S  # noqa: E402
from tests.nodes._graph import REPO, call, has_subscriber, spin_until, start, stop  # noqa: E402

PROFILE = "hold:3000:0.3,ramp:3800:1000"
RUN_S = 1.5  # simulated: the rub onset at ~0.7 s and its latch, with margin
PLANES = ("brg1", "disk1", "disk2", "brg2")


def _bag_count(bag_dir, topic: str) -> int:
    """Messages on ``topic`` in the bag as last committed (0 while it is not there or mid-commit)."""
    from rosbags.rosbag2 import Reader

    time.sleep(0.2)  # a poll rate: opening the bag costs the spin loop time
    try:
        with Reader(bag_dir) as reader:
            return sum(c.msgcount for c in reader.connections if c.topic == topic)
    except Exception:  # not yet created, or caught between the MCAP and metadata.yaml of a commit
        return 0


def _stable(counter, quiet_s: float):
    """A condition that holds once ``counter()`` has not changed for ``quiet_s`` (a drained queue)."""
    state = {"n": -1, "since": time.monotonic()}

    def cond() -> bool:
        n = counter()
        if n != state["n"]:
            state["n"], state["since"] = n, time.monotonic()
        return time.monotonic() - state["since"] >= quiet_s

    return cond


def test_live_rub_diagnosis_matches_the_offline_diagnosis_of_the_bag(ros_env, tmp_path) -> None:
    bag_dir = tmp_path / "bag"
    # The simulator first, up and paused before the others start: the recorder and the monitor then match
    # its publishers as they come up, rather than while it is still building its model.
    simulator = start("nodes.simulator_node", ros_env, "real_time_factor:=2.0", "start_paused:=true",
                      log=tmp_path / "simulator.log")
    procs = [simulator]
    rclpy.init()
    node = rclpy.create_node("diagnostics_test")
    n_blocks = [0]
    try:
        arrays: list[DiagnosticArray] = []
        events: list[ConditionEvent] = []
        features: list[RevolutionFeatures] = []
        deep = rclpy.qos.QoSProfile(depth=1000)
        node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS.name, arrays.append, deep)
        node.create_subscription(ConditionEvent, topics.EVENTS.name, events.append, deep)
        node.create_subscription(RevolutionFeatures, topics.FEATURES.name, features.append, deep)
        node.create_subscription(topics.PROBES.msgtype, topics.PROBES.name,
                                 lambda _raw: n_blocks.__setitem__(0, n_blocks[0] + 1), deep, raw=True)
        resume = node.create_client(Trigger, "/rig/resume")
        spin_until(node, lambda: resume.wait_for_service(timeout_sec=0.05), 120.0, "the simulator", procs)
        # One process at a time, each once the previous is in the graph: participants that come up together
        # can miss each other's first discovery announcements and match only seconds later.
        diag = start("nodes.diagnostics_node", ros_env, log=tmp_path / "diagnostics.log")
        procs.append(diag)
        spin_until(node, lambda: all(has_subscriber(node, t.name, "rig_diagnostics")
                                     for t in (topics.PROBES, topics.KEYPHASOR, topics.SPEED)),
                   30.0, "the monitor's subscriptions", procs)
        speed = start("nodes.speed_command_node", ros_env, f"profile:={PROFILE}", log=tmp_path / "speed.log")
        procs.append(speed)
        spin_until(node, lambda: has_subscriber(node, topics.SPEED_COMMAND.name, "rig_speed_command"), 30.0,
                   "the speed node", procs)
        recorder = start("nodes.recorder_node", ros_env, f"bag_dir:={bag_dir}", "use_sim_time:=true",
                         log=tmp_path / "recorder.log")
        procs.append(recorder)
        spin_until(node, lambda: all(has_subscriber(node, t.name, "rig_recorder") for t in topics.RECORDED),
                   30.0, "the recorder's subscriptions", procs)
        # The other side of the matching, which the graph does not show: the monitor's writers matching the
        # recorder (its first event comes 0.35 s after the resume). A second was not always enough on a
        # loaded 2-core host.
        settle = time.monotonic() + 3.0
        spin_until(node, lambda: time.monotonic() > settle, 5.0, "discovery to settle", procs)
        resumed = call(node, resume, Trigger.Request(), 30.0, "/rig/resume")
        assert resumed.success, resumed.message

        def rub_seen() -> bool:
            return any(e.condition == "rub" and e.probe == "disk2" and e.active for e in events)

        spin_until(node, rub_seen, 30.0, "a rub event at disk2", procs)
        spin_until(node, lambda: features and features[-1].t_end_s >= RUN_S, 30.0, f"{RUN_S} s of data",
                   procs)

        # /diagnostics: every plane and condition, named rotor_rig/<plane>/<condition>; rub at disk2 is ERROR.
        names = {s.name for s in arrays[-1].status}
        conditions = ("rub", "alert", "danger", "subharmonic", "oil_whirl", "chaos", "resonance")
        assert {f"rotor_rig/{p}/{c}" for p in PLANES for c in conditions} <= names
        assert {s.hardware_id for s in arrays[-1].status} >= set(PLANES)
        rub = [s for a in arrays for s in a.status if s.name == "rotor_rig/disk2/rub"]
        assert any(s.level == DiagnosticStatus.ERROR for s in rub)
        err = next(s for s in rub if s.level == DiagnosticStatus.ERROR)
        assert "\n" not in err.message and "rub" in err.message
        assert any(kv.key == "score" for kv in err.values)
        assert not [e for e in events if e.condition == "rub" and e.probe != "disk2"]
        # Published once per second of simulation time (here at 1 s) and at once with each event.
        stamps = [a.header.stamp.sec + 1e-9 * a.header.stamp.nanosec for a in arrays]
        assert any(1.0 <= t <= 1.02 for t in stamps), stamps
        assert len(arrays) <= len(events) + 2, stamps
        # Features: one per revolution, contiguous indices, all planes analysed.
        revs = [f.revolution for f in features]
        assert revs == list(range(revs[0], revs[0] + len(revs)))
        assert set(features[-1].plane_names) == set(PLANES)

        # Stop in order: the simulator, then the monitor once it has drained its queue, the recorder last
        # once its bag holds every block and event.
        assert stop(simulator) == 0
        # The blocks still on their way to this node are counted too, as the bag will hold them.
        # Quiet for longer than a block may wait for its pulse (the last blocks have none after them).
        spin_until(node, _stable(lambda: len(features) + len(events) + n_blocks[0], HOLD_S + 1.0), 30.0,
                   "the monitor to drain")
        assert stop(diag) == 0
        assert stop(speed) == 0
        in_bag = [(0, 0)]

        def caught_up() -> bool:
            in_bag[0] = (_bag_count(bag_dir, topics.PROBES.name), _bag_count(bag_dir, topics.EVENTS.name))
            return in_bag[0][0] >= n_blocks[0] and in_bag[0][1] >= len(events)

        try:
            spin_until(node, caught_up, 30.0, "the recorder to catch up", [recorder])
        except AssertionError as e:
            log = (tmp_path / "recorder.log").read_text()[-1500:]
            raise AssertionError(f"{e}: the bag holds {in_bag[0]} probe blocks and events of "
                                 f"{(n_blocks[0], len(events))} sent; recorder log:\n{log}") from None
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        codes = [stop(p) for p in procs]  # in start order: the recorder last
    logs = {f: (tmp_path / f).read_text()[-1500:]
            for f in ("simulator.log", "speed.log", "diagnostics.log", "recorder.log")}
    assert codes == [0] * 4, logs

    from rotor_rig.recording import read_recording

    rec = read_recording(bag_dir)
    assert len(rec.blocks) == n_blocks[0]
    assert len(rec.event_messages) == len(events)
    assert rec.events and len(rec.truth_t_s) > 0 and rec.truth_in_contact.any()

    out = subprocess.run([sys.executable, "-m", "rotor_rig", "diagnose", str(bag_dir), "--json"], cwd=REPO,
                         env=ros_env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    offline = json.loads(out.stdout)
    from rotor_rig.diagnostics.event_io import event_to_json

    live = [event_to_json(e) for e in rec.events]  # every field, value, detail and revolution included
    assert offline["events"] == live
    received = {(e.condition, e.probe, e.onset_s, e.active) for e in events}  # what this node saw live
    assert received == {(e.condition, e.probe, e.onset_s, a) for e, a in rec.event_messages}
    assert "rub" in {e["condition"] for e in offline["events"]}
    assert offline["summary"]["revolutions_analysed"] == len(features)
    assert offline["summary"]["conditions"]["rub"] == sum(e.condition == "rub" for e in rec.events)


def _diagnose(*args: str, env=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rotor_rig", "diagnose", *args], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=180)


def test_diagnose_refuses_a_missing_or_corrupt_bag_with_one_line(tmp_path) -> None:
    missing = _diagnose(str(tmp_path / "nope"))
    assert missing.returncode == 1 and missing.stdout == ""
    assert missing.stderr.count("\n") == 1 and "no such recording" in missing.stderr
    (tmp_path / "empty").mkdir()
    assert "no recording in it" in _diagnose(str(tmp_path / "empty")).stderr
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "bag_0.mcap").write_bytes(b"\x89MCAP0\r\n" + b"not an mcap file" * 10)
    corrupt = _diagnose(str(bad), "--json")
    assert corrupt.returncode == 1 and corrupt.stdout == ""
    assert corrupt.stderr.count("\n") == 1 and "corrupt at byte 8 " in corrupt.stderr, corrupt.stderr
    assert _diagnose().returncode == 2
    assert _diagnose(str(bad), "--set", "rub.clearance=-1").returncode == 2


def test_event_messages_round_trip() -> None:
    import math

    from nodes import convert
    from rotor_rig.diagnostics import Event

    active = Event("oil_whirl", "brg1", 1.25, None, 0.47, 60, 3e-6, "forward line at constant order")
    msg = convert.condition_event_to_msg(active, True)
    assert msg.active and math.isnan(msg.clear_s) and convert.stamp_s(msg.header.stamp) == 1.25
    assert convert.condition_event_from_msg(msg) == active
    cleared = Event("rub", "disk2", 0.5, 0.75, None, 20, None, "")
    msg = convert.condition_event_to_msg(cleared, False)
    assert not msg.active and math.isnan(msg.order) and math.isnan(msg.value)
    assert convert.condition_event_from_msg(msg) == cleared and convert.stamp_s(msg.header.stamp) == 0.75


def test_diagnose_recording_equals_any_other_feeding_of_the_same_data() -> None:
    """The offline order (by time, as published) and a coarser one (1000-sample blocks, each followed by its
    pulses) agree. (Not any order: pulses held back beyond ``keyphasor_latency_s`` of data count as lost.)"""
    import numpy as np

    from rotor_rig.config import load_config
    from rotor_rig.diagnostics import Monitor
    from rotor_rig.model import build_model
    from rotor_rig.probes import ProbeBlock, ProbeSetup, keyphasor_times
    from rotor_rig.recording import RigRecording, diagnose_recording, feed_order, monitor_config
    from rotor_rig.reduced_model import reduce_model
    from rotor_rig.solver.simulator import Simulator
    from rotor_rig.speed import RPM, SpeedProfile

    cfg = load_config()
    sim = Simulator(reduce_model(build_model(cfg)), SpeedProfile.parse(PROFILE))
    setup = ProbeSetup.default(cfg)
    rec = RigRecording(bag_dir=REPO)
    kp, speed = [], []
    for _ in range(110):
        chunk = sim.advance(0.01)
        rec.blocks.append(setup.block(sim, chunk))
        kp += [float(t) for t in keyphasor_times(chunk)]
        speed.append((float(chunk.t_s[-1]), float(chunk.speed_rad_s[-1] / RPM)))
    rec.keyphasor_s = np.array(kp)
    rec.speed_t_s, rec.speed_rpm = (np.array(v) for v in zip(*speed, strict=True))
    kinds = [k for k, _ in feed_order(rec)]
    assert kinds[:2] == ["block", "speed"] and kinds.count("keyphasor") == len(kp)
    offline = diagnose_recording(rec, cfg)
    assert "rub" in {e.condition for e in offline.events}

    whole = np.hstack([b.data for b in rec.blocks])
    whole.flags.writeable = False
    b0 = rec.blocks[0]
    one = ProbeBlock(b0.t0_ns, b0.fs_hz, b0.names, b0.angles_deg, b0.nodes, b0.units, whole, 0)
    other = Monitor(monitor_config(cfg))
    for b in one.split(1000):  # each block after the speeds before its end, and then its pulses
        t_end = (b.first_sample_index + b.n_samples) / b.fs_hz
        while speed and speed[0][0] < t_end:
            other.feed_speed(*speed.pop(0))
        other.feed_block(b)
        while kp and kp[0] < t_end:
            other.feed_keyphasor(kp.pop(0))
    assert offline.events == other.events
    assert offline.features == other.features


def test_blocks_ahead_of_their_keyphasor_pulses_raise_no_sensor_fault(ros_env, tmp_path) -> None:
    """Behind a backlog the node's probe reader can run seconds of data ahead of its keyphasor reader. The
    node must hold the blocks until their pulses are in (a healthy steady run: no event at all), as long as
    pulses keep coming, here for 3 HOLD_S (more than the monitor's 1-s allowance for late pulses); it feeds
    a block without its pulse only once pulses have stopped for HOLD_S (then the pulse is really missing)."""
    from nodes import convert
    from rotor_rig.config import load_config
    from rotor_rig.model import build_model
    from rotor_rig.probes import ProbeSetup, keyphasor_times
    from rotor_rig.reduced_model import reduce_model
    from rotor_rig.solver.simulator import Simulator
    from rotor_rig.speed import SpeedProfile

    cfg = load_config()
    sim = Simulator(reduce_model(build_model(cfg)), SpeedProfile.constant(3000.0))
    setup = ProbeSetup.default(cfg)
    blocks, pulses, speeds = [], [], []
    for _ in range(300):  # 3 s of data in 10-ms blocks
        speed = topics.SPEED.msgtype()  # the speed in force, so the monitor expects a pulse every 20 ms
        speed.header.stamp, speed.speed_rpm = convert.time_msg(convert.s_to_ns(sim.t_s)), 3000.0
        speeds.append(speed)
        chunk = sim.advance(0.01)
        blocks.append(convert.probe_block_to_msg(setup.block(sim, chunk)))
        pulses += [convert.keyphasor_to_msg(float(t)) for t in keyphasor_times(chunk)]
    rclpy.init()
    node = rclpy.create_node("diagnostics_hold_test")
    diag = start("nodes.diagnostics_node", ros_env, log=tmp_path / "diagnostics.log")
    try:
        events: list[ConditionEvent] = []
        features: list[RevolutionFeatures] = []
        deep = rclpy.qos.QoSProfile(depth=1000)
        node.create_subscription(ConditionEvent, topics.EVENTS.name, events.append, deep)
        node.create_subscription(RevolutionFeatures, topics.FEATURES.name, features.append, deep)
        probes = node.create_publisher(topics.PROBES.msgtype, topics.PROBES.name, deep)
        kp = node.create_publisher(topics.KEYPHASOR.msgtype, topics.KEYPHASOR.name, deep)
        speed = node.create_publisher(topics.SPEED.msgtype, topics.SPEED.name, deep)
        spin_until(node, lambda: all(has_subscriber(node, t.name, "rig_diagnostics")
                                     for t in (topics.PROBES, topics.KEYPHASOR, topics.SPEED)), 30.0,
                   "the monitor's subscriptions", [diag])
        spin_until(node, lambda: all(p.get_subscription_count() for p in (probes, kp, speed)), 10.0,
                   "the monitor's readers to match", [diag])
        for s, b in zip(speeds, blocks, strict=True):  # every block first, 3 s of data ahead of the pulses
            speed.publish(s)
            probes.publish(b)
        time.sleep(0.3)
        for p in pulses:  # a reader that lags and catches up slowly: the last block waits 3 HOLD_S + 0.3 s
            kp.publish(p)
            time.sleep(3 * HOLD_S / len(pulses))
        n_revs = len(pulses) - 1
        spin_until(node, lambda: len(features) >= n_revs - 2, 30.0, "the revolutions' features", [diag])
        spin_until(node, _stable(lambda: len(events) + len(features), 1.5), 10.0, "the node to go quiet",
                   [diag])
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        code = stop(diag)
    assert code == 0, (tmp_path / "diagnostics.log").read_text()[-2000:]
    assert [(e.condition, e.probe, e.detail) for e in events] == []
