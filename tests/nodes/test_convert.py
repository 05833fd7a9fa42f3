"""`nodes.convert`: each rig message's ``to_msg`` / ``from_msg`` pair gives back the library object through
CDR, and `rig_outputs_to_msgs` keeps the simulator's publishing order."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from nodes import convert, topics
from rotor_rig import rig
from rotor_rig.faults import FaultEntry, FaultSchedule
from rotor_rig.forces.parameters import Unbalance
from rotor_rig.probes import ProbeBlock
from rotor_rig.rig.live_faults import FaultAnswer, FaultRequest
from rotor_rig.speed import RPM

pytestmark = pytest.mark.ros


def _through_cdr(msg):
    return deserialize_message(serialize_message(msg), type(msg))


def test_speed_state_round_trip() -> None:
    s = rig.SpeedState(t_s=1.25, speed_rad_s=3000.0 * RPM, accel_rad_s2=0.0, phase_rad=1.5,
                       setpoint_rad_s=3000.0 * RPM, mode="hold", trajectory_sequence=3,
                       trajectory_applied_s=0.5)
    back = convert.speed_state_from_msg(_through_cdr(convert.speed_state_to_msg(s)))
    assert back.t_s == s.t_s and back.mode == "hold" and back.trajectory_sequence == 3
    assert back.speed_rad_s == pytest.approx(s.speed_rad_s, rel=1e-15) and back.phase_rad == s.phase_rad
    # The phase goes out wrapped to [0, 2π).
    wrapped = convert.speed_state_to_msg(rig.SpeedState(0.0, 0.0, 0.0, 2 * math.pi + 0.25, 0.0, "idle"))
    assert wrapped.phase_rad == pytest.approx(0.25, abs=1e-12)


def test_ground_truth_round_trip() -> None:
    g = rig.GroundTruth(0.5, rig.RubContact(11, True, 12.5, 1e-6, 0.25),
                        (rig.BearingState(2, 0.3, 1e-5, -2e-5), rig.BearingState(20, 0.4, 3e-5, 4e-5)))
    assert convert.ground_truth_from_msg(_through_cdr(convert.ground_truth_to_msg(g))) == g
    no_rub = rig.GroundTruth(0.5, None, ())
    assert convert.ground_truth_from_msg(convert.ground_truth_to_msg(no_rub)) == no_rub
    faults = rig.FaultState((4.1e-4, -2e-6), (4e-4, 0.0), 3e-4, 2e9, 0.12,
                            (Unbalance(5, 1.5e-4, 0.25), Unbalance(9, 2.5e-4, -1.0)),
                            ((100.0, 0.0), (-3.5, 60.25)), 5, 0.3)
    with_faults = rig.GroundTruth(0.5, g.rub, g.bearings, faults)
    msg = _through_cdr(convert.ground_truth_to_msg(with_faults))
    assert (msg.stator_x_m, msg.stator_offset_x_m, msg.crack_element) == (4.1e-4, 4e-4, 5)
    assert convert.ground_truth_from_msg(msg) == with_faults


def test_fault_messages_round_trip() -> None:
    request = FaultRequest("disk2.eccentricity", 1e-3, ramp_s=0.5, at_s=6.0, id=9)
    assert convert.fault_command_from_msg(_through_cdr(convert.fault_command_to_msg(request))) == request
    answer = FaultAnswer(9, True, "", FaultEntry(6.25, "disk2.eccentricity", 1e-3, 0.5), 6.0, 0.25)
    msg = _through_cdr(convert.fault_status_to_msg(answer, 5.5))
    assert convert.stamp_s(msg.header.stamp) == 5.5 and convert.fault_status_from_msg(msg) == answer
    schedule = FaultSchedule.of([FaultEntry(1.0, "rub.clearance", 3e-4, 2.0),
                                 FaultEntry(1.0, "disk1.phase_deg", 90.0),
                                 FaultEntry(0.5, "crack.stiffness_loss", 0.2)])
    msg = _through_cdr(convert.fault_schedule_to_msg(schedule, 1.5, 3, resets=1))
    assert (msg.sequence, msg.resets, convert.stamp_s(msg.header.stamp)) == (3, 1, 1.5)
    assert convert.fault_schedule_from_msg(msg) == schedule  # equal times keep their order


def test_speed_trajectory_round_trip() -> None:
    t = rig.SpeedTrajectory(4, (1.0, 1.6), (3000.0, 3600.0), "ramp", 1.6, 7, "runup", 0.75)
    msg = _through_cdr(convert.speed_trajectory_to_msg(t))
    assert msg.start_s == 1.0 and convert.speed_trajectory_from_msg(msg) == t


def test_sim_stats_round_trip() -> None:
    s = rig.RigStats(2.5, 0.99, 1.0, 250, 1, 12345, 2, False, "", 1)
    msg = _through_cdr(convert.sim_stats_to_msg(s))
    assert convert.stamp_s(msg.header.stamp) == 2.5 and convert.sim_stats_from_msg(msg) == s


def test_probe_block_keyphasor_and_clock_round_trip() -> None:
    data = np.arange(6.0).reshape(2, 3)
    data.flags.writeable = False
    b = ProbeBlock(1_000_000, 25600.0, ("a", "b"), (45.0, 135.0), (8, 8), "m", data, 25)
    back = convert.probe_block_from_msg(_through_cdr(convert.probe_block_to_msg(b)))
    np.testing.assert_array_equal(back.data, data)
    assert (back.t0_ns, back.names, back.first_sample_index) == (b.t0_ns, b.names, 25)
    assert convert.keyphasor_from_msg(_through_cdr(convert.keyphasor_to_msg(0.123456789))) == 0.123456789
    assert convert.clock_from_msg(_through_cdr(convert.clock_to_msg(3.5))) == 3.5


def test_rig_outputs_in_publishing_order() -> None:
    zeros = np.zeros((1, 4))
    zeros.flags.writeable = False
    b = ProbeBlock(0, 25600.0, ("a",), (45.0,), (8,), "m", zeros, 0)
    speed = rig.SpeedState(0.0099, 1.0, 0.0, 0.0, 1.0, "hold")
    out = rig.RigOutputs(0.01, b, np.array([0.002, 0.004]), speed, rig.GroundTruth(0.0099, None, ()))
    names = [t.name for t, _ in convert.rig_outputs_to_msgs(out)]
    assert names == [topics.PROBES.name, topics.KEYPHASOR.name, topics.KEYPHASOR.name, topics.SPEED.name,
                     topics.GROUND_TRUTH.name, topics.CLOCK.name]
    empty = rig.RigOutputs(0.01, None, np.array([]), None, None)
    assert [t.name for t, _ in convert.rig_outputs_to_msgs(empty)] == [topics.CLOCK.name]
