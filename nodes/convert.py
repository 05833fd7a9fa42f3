"""The one place that maps rotor_rig library dataclasses to and from rotor_rig_msgs (and standard types)."""

from __future__ import annotations

import array
import math

import numpy as np
from builtin_interfaces.msg import Time
from rosgraph_msgs.msg import Clock
from rotor_rig_msgs.msg import (
    BearingState,
    GroundTruth,
    ProbeBlock,
    RubContact,
    SimStats,
    SpeedState,
    SpeedStatus,
    SpeedTrajectory,
)
from rotor_rig_msgs.msg import SpeedCommand as SpeedCommandMsg
from sensor_msgs.msg import TimeReference

from rotor_rig import probes as lib_probes
from rotor_rig.solver.simulator import RubState
from rotor_rig.speed import RPM
from rotor_rig.speed_command import CommanderStatus, CommandResult
from rotor_rig.speed_command import SpeedCommand as LibSpeedCommand

FRAME = "rig"


def time_msg(t_ns: int) -> Time:
    """Integer nanoseconds to builtin_interfaces/Time."""
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def s_to_ns(t_s: float) -> int:
    return int(round(t_s * 1e9))


def clock_msg(t_s: float) -> Clock:
    return Clock(clock=time_msg(s_to_ns(t_s)))


def probe_block_msg(block: lib_probes.ProbeBlock) -> ProbeBlock:
    """A library ProbeBlock as a message: channel-major data[c*n + k], stamp = first sample."""
    msg = ProbeBlock()
    msg.header.stamp = time_msg(block.t0_ns)
    msg.header.frame_id = FRAME
    msg.sample_rate_hz = float(block.fs_hz)
    msg.channel_names = list(block.names)
    msg.mounting_angles_deg = array.array("d", block.angles_deg)
    msg.nodes = array.array("i", block.nodes)
    msg.units = block.units
    msg.samples_per_channel = int(block.n_samples)
    msg.data = array.array("d", np.ascontiguousarray(block.data, dtype=np.float64).tobytes())
    msg.first_sample_index = int(block.first_sample_index)
    return msg


def keyphasor_msg(t_s: float) -> TimeReference:
    stamp = time_msg(s_to_ns(t_s))
    msg = TimeReference(time_ref=stamp, source="keyphasor")
    msg.header.stamp = stamp
    return msg


def speed_state_msg(t_s: float, speed_rad_s: float, accel_rad_s2: float, phase_rad: float,
                    status: CommanderStatus) -> SpeedState:
    msg = SpeedState(speed_rpm=float(speed_rad_s / RPM), setpoint_rpm=float(status.setpoint_rpm),
                     acceleration_rpm_per_s=float(accel_rad_s2 / RPM),
                     phase_rad=float(math.fmod(phase_rad, 2 * math.pi)) % (2 * math.pi), mode=status.mode)
    msg.header.stamp = time_msg(s_to_ns(t_s))
    msg.header.frame_id = FRAME
    return msg


def ground_truth_msg(t_s: float, rub_node: int, rub: RubState, bearing_nodes: tuple[int, ...],
                     ecc: np.ndarray, bearing_xy: np.ndarray) -> GroundTruth:
    """Rub: maxima over the chunk (in_contact if any sample touched); bearings: state at the chunk's end.

    ``ecc`` has shape (n_samples, n_bearings), ``bearing_xy`` (n_bearings, 2) [m].
    """
    msg = GroundTruth()
    msg.header.stamp = time_msg(s_to_ns(t_s))
    msg.header.frame_id = FRAME
    if len(rub.in_contact):
        msg.rub = [RubContact(node=int(rub_node), in_contact=bool(np.any(rub.in_contact)),
                              normal_force_n=float(np.max(rub.normal_force_n)),
                              penetration_m=float(np.max(rub.penetration_m)),
                              friction_torque_nm=float(np.max(np.abs(rub.friction_torque_nm))))]
    if len(ecc):
        msg.bearings = [BearingState(node=int(n), eccentricity_ratio=float(ecc[-1, i]),
                                     x_m=float(bearing_xy[i, 0]), y_m=float(bearing_xy[i, 1]))
                        for i, n in enumerate(bearing_nodes)]
    return msg


def sim_stats_msg(stamp: Time, rtf: float, target_rtf: float, chunks: int, late: int, sim_t_s: float,
                  steps: int, late_trajectories: int = 0, paused: bool = False) -> SimStats:
    msg = SimStats(real_time_factor=float(rtf), target_real_time_factor=float(target_rtf), chunks=int(chunks),
                   late_chunks=int(late), sim_time_s=float(sim_t_s), solver_steps=int(steps),
                   late_trajectories=int(late_trajectories), paused=bool(paused))
    msg.header.stamp = stamp
    return msg


def speed_command_from_msg(msg: SpeedCommandMsg, default_rate_rpm_per_s: float) -> LibSpeedCommand:
    """A SpeedCommand message as the library's; a rate of 0 means ``default_rate_rpm_per_s``."""
    rate = default_rate_rpm_per_s if msg.rate_rpm_per_s == 0.0 else msg.rate_rpm_per_s
    return LibSpeedCommand(command=msg.command, target_rpm=msg.target_rpm, from_rpm=msg.from_rpm,
                           to_rpm=msg.to_rpm, rate_rpm_per_s=rate, duration_s=msg.duration_s,
                           profile=msg.profile, id=int(msg.id))


def speed_status_msg(stamp: Time, result: CommandResult) -> SpeedStatus:
    a = result.active
    msg = SpeedStatus(active_id=int(a.command_id), active_command=a.command, accepted=bool(result.accepted),
                      reason=result.reason, setpoint_rpm=float(a.setpoint_rpm))
    msg.header.stamp = stamp
    return msg


def speed_trajectory_msg(t_issued_s: float, sequence: int, command_id: int, command: str, mode: str,
                         mode_end_s: float, knots_t_s: list[float],
                         knots_rpm: list[float]) -> SpeedTrajectory:
    msg = SpeedTrajectory(sequence=int(sequence), command_id=int(command_id), command=command, mode=mode,
                          mode_end_s=float(mode_end_s), start_s=float(knots_t_s[0]),
                          t_s=array.array("d", knots_t_s), speed_rpm=array.array("d", knots_rpm))
    msg.header.stamp = time_msg(s_to_ns(t_issued_s))
    return msg


def mode_at(traj: SpeedTrajectory, t_s: float, applied_s: float) -> str:
    """The drive mode at ``t_s`` of a trajectory applied from ``applied_s`` (delayed if after its start)."""
    if t_s < applied_s:
        return "idle"  # not yet in force (the previous mode would do better, but it has ended by then)
    return traj.mode if t_s < traj.mode_end_s + (applied_s - traj.start_s) else "idle"
