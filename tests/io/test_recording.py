"""`rotor_rig.recording`: the ROS-free reader of rig bags gives the values rclpy and ``nodes/convert.py``
give for the same messages, its topic table agrees with ``nodes/topics.py``, and `run_summary` and the
stream come from the same pass."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.serialization import serialize_message  # noqa: E402
from rotor_rig_msgs.msg import (  # noqa: E402
    ConditionEvent,
    FaultEntry,
    FaultSchedule,
    GroundTruth,
    ProbeBlock,
    RubContact,
    SimStats,
    SpeedState,
)
from sensor_msgs.msg import TimeReference  # noqa: E402

from nodes import topics as ros_topics  # noqa: E402
from rotor_rig.bag import BagWriter  # noqa: E402
from rotor_rig.faults import FaultEntry as LibFaultEntry  # noqa: E402
from rotor_rig.faults import FaultSchedule as LibFaultSchedule  # noqa: E402
from rotor_rig.recording import (  # noqa: E402
    EventMessage,
    SpeedReading,
    read_recording,
    run_summary,
    stream_recording,
    topics,
)
from rotor_rig.rig import RigStats  # noqa: E402


def test_topic_table_agrees_with_the_nodes() -> None:
    ros = {t.name: t.type_name for t in (*ros_topics.RECORDED, ros_topics.EVENTS, ros_topics.STATS)}
    for name, type_name in topics.TYPES.items():
        assert ros[name] == type_name


def _stamp(msg, t_ns: int) -> None:
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    """Three 0.01-s chunks of two channels (the last out of order), keyphasors, speeds, truth, stats, an
    event's onset and clear, and fault schedules of two runs (the later run's first, in log time)."""
    path = tmp_path_factory.mktemp("rec") / "bag"
    rng = np.random.default_rng(3)
    with BagWriter(path) as w:
        for name, type_name in topics.TYPES.items():
            w.add_topic(name, type_name)
        for k in (0, 2, 1):
            t_ns = k * 10_000_000
            b = ProbeBlock(sample_rate_hz=25600.0, channel_names=["disk2_x", "disk2_y"],
                           mounting_angles_deg=[45.0, 135.0], nodes=[5, 5], units="m",
                           samples_per_channel=256, data=rng.normal(size=512).tolist(),
                           first_sample_index=256 * k)
            _stamp(b, t_ns)
            w.write(topics.PROBES, t_ns, serialize_message(b))
            s = SpeedState(speed_rpm=3000.0 + k / 3, mode="hold")
            _stamp(s, t_ns + 10_000_000)
            w.write(topics.SPEED, t_ns + 10_000_000, serialize_message(s))
            g = GroundTruth(rub=[RubContact(node=5, in_contact=k == 2, normal_force_n=1.5 * k,
                                            penetration_m=1e-6 * k)])
            _stamp(g, t_ns + 10_000_000)
            w.write(topics.GROUND_TRUTH, t_ns + 10_000_000, serialize_message(g))
            kp = TimeReference(source="keyphasor")
            kp.time_ref.sec, kp.time_ref.nanosec = 0, t_ns + 3_333_333
            kp.header.stamp = kp.time_ref
            w.write(topics.KEYPHASOR, t_ns + 3_333_333, serialize_message(kp))
        st = SimStats(real_time_factor=2.5, target_real_time_factor=0.0, late_chunks=4, late_trajectories=1,
                      sim_time_s=0.03)
        _stamp(st, 30_000_000)
        w.write(topics.STATS, 30_000_000, serialize_message(st))
        for active, t_ns in ((True, 10_000_000), (False, 20_000_000)):
            e = ConditionEvent(condition="rub", probe="disk2", onset_s=0.01,
                               clear_s=math.nan if active else 0.02, order=math.nan, revolution=3,
                               value=1.25, detail="rub score 1.25", active=active)
            _stamp(e, t_ns)
            w.write(topics.EVENTS, t_ns, serialize_message(e))
        first = [FaultEntry(t_s=0.02, key="disk2.eccentricity", value=1e-3)]
        live = FaultEntry(t_s=0.0251953125, key="rub.clearance", value=3e-4, ramp_s=0.5)
        for resets, sequence, t_ns, entries in ((0, 1, 5_000_000, first), (0, 2, 15_000_000, [*first, live]),
                                                (1, 1, 0, [])):
            m = FaultSchedule(sequence=sequence, resets=resets, entries=entries)
            _stamp(m, t_ns)
            w.write(topics.FAULT_SCHEDULE, t_ns, serialize_message(m))
    return path


def test_read_recording_gives_library_objects(bag: Path) -> None:
    rec = read_recording(bag)
    assert [b.first_sample_index for b in rec.blocks] == [0, 256, 512]
    b = rec.blocks[1]
    assert b.data.shape == (2, 256) and not b.data.flags.writeable and b.data.dtype == np.float64
    assert (b.t0_ns, b.fs_hz, b.names, b.angles_deg, b.nodes, b.units) == (
        10_000_000, 25600.0, ("disk2_x", "disk2_y"), (45.0, 135.0), (5, 5), "m")
    np.testing.assert_array_equal(rec.keyphasor_s, [0.003333333, 0.013333333, 0.023333333])
    np.testing.assert_array_equal(rec.speed_rpm, [3000.0, 3000.0 + 1 / 3, 3000.0 + 2 / 3])
    np.testing.assert_array_equal(rec.truth_in_contact, [False, False, True])
    np.testing.assert_array_equal(rec.truth_normal_force_n, [0.0, 1.5, 3.0])
    assert rec.last_stats == RigStats(0.03, 2.5, 0.0, 0, 4, 0, 1)
    assert [a for _, a in rec.event_messages] == [True, False]
    (e,) = rec.events
    assert (e.clear_s, e.order, e.value, e.revolution) == (0.02, None, 1.25, 3)
    assert [(r.resets, r.sequence, r.t_s) for r in rec.fault_schedules] == [(1, 1, 0.0), (0, 1, 0.005),
                                                                            (0, 2, 0.015)]
    assert rec.fault_schedule == LibFaultSchedule.empty()  # the last run's: it has none
    assert rec.fault_schedules[2].schedule == LibFaultSchedule.of([
        LibFaultEntry(0.02, "disk2.eccentricity", 1e-3),
        LibFaultEntry(0.0251953125, "rub.clearance", 3e-4, 0.5)])


def test_a_recording_without_fault_schedules_has_an_empty_one(tmp_path: Path) -> None:
    path = tmp_path / "bag"
    with BagWriter(path) as w:
        c = w.add_topic(topics.SPEED, topics.TYPES[topics.SPEED])
        w.write(c, 0, serialize_message(SpeedState(speed_rpm=1000.0)))
    rec = read_recording(path)
    assert rec.fault_schedules == [] and not rec.fault_schedule


def test_run_summary_from_the_same_pass(bag: Path) -> None:
    s = run_summary(read_recording(bag), [t.name for t in ros_topics.RECORDED])
    assert list(s["messages"])[:len(ros_topics.RECORDED)] == [t.name for t in ros_topics.RECORDED]
    assert s["messages"][topics.PROBES] == 3 and s["messages"]["/clock"] == 0
    assert s["messages_missing"] == {"/clock": 3, topics.SPEED: 0, topics.GROUND_TRUTH: 0}
    assert (s["probe_blocks"], s["probes_contiguous"], s["probe_gaps"], s["probe_first_sample_index"]) == (
        3, True, 0, 0)
    assert s["sim_duration_s"] == 768 / 25600.0
    assert s["rub_contact_fraction"] == 1 / 3 and (s["late_chunks"], s["late_trajectories"]) == (4, 1)
    assert s["events"] == [{"condition": "rub", "probe": "disk2", "onset_s": 0.01, "clear_s": 0.02,
                            "order": None}]


def test_stream_recording_in_log_time_order(bag: Path) -> None:
    items = list(stream_recording(bag))
    assert {type(v) for _, v in items} >= {SpeedReading, RigStats, EventMessage, float}
    blocks = [v.first_sample_index for t, v in items if t == topics.PROBES]
    assert blocks == [0, 256, 512]  # log-time order, not file order
    assert not any(t == topics.GROUND_TRUTH for t, _ in items)


def test_view_help_states_the_converters_defaults() -> None:
    from rotor_rig.cli import view as cli_view
    from rotor_rig.view import recording as view_recording

    assert cli_view.WAVEFORM_BUDGET == view_recording.WAVEFORM_BUDGET
    assert cli_view.MIN_POINTS_PER_S == view_recording.MIN_POINTS_PER_S
