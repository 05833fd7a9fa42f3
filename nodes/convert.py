"""The one place that maps rotor_rig library dataclasses to and from rotor_rig_msgs (and standard types)."""

from __future__ import annotations

import array
import math

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rosgraph_msgs.msg import Clock
from rotor_rig_msgs.msg import (
    BearingState,
    ConditionEvent,
    GroundTruth,
    ProbeBlock,
    RevolutionFeatures,
    RubContact,
    SimStats,
    SpeedState,
    SpeedStatus,
    SpeedTrajectory,
)
from rotor_rig_msgs.msg import SpeedCommand as SpeedCommandMsg
from sensor_msgs.msg import TimeReference

from rotor_rig import probes as lib_probes
from rotor_rig.diagnostics import Event, Features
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


def stamp_ns(stamp: Time) -> int:
    """builtin_interfaces/Time to integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def stamp_s(stamp: Time) -> float:
    """builtin_interfaces/Time to seconds (the float nearest to its nanoseconds)."""
    return stamp_ns(stamp) / 1e9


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


def probe_block_from_msg(msg: ProbeBlock) -> lib_probes.ProbeBlock:
    """A ProbeBlock message as the library's (data read-only, shape (channels, samples_per_channel))."""
    n = int(msg.samples_per_channel)
    data = np.frombuffer(msg.data, dtype=np.float64).reshape(len(msg.channel_names), n).copy()
    data.flags.writeable = False
    return lib_probes.ProbeBlock(stamp_ns(msg.header.stamp), float(msg.sample_rate_hz),
                                 tuple(msg.channel_names), tuple(float(a) for a in msg.mounting_angles_deg),
                                 tuple(int(n) for n in msg.nodes), msg.units, data,
                                 int(msg.first_sample_index))


def keyphasor_msg(t_s: float) -> TimeReference:
    stamp = time_msg(s_to_ns(t_s))
    msg = TimeReference(time_ref=stamp, source="keyphasor")
    msg.header.stamp = stamp
    return msg


def keyphasor_from_msg(msg: TimeReference) -> float:
    """The keyphasor instant (s) of a /rig/keyphasor message."""
    return stamp_s(msg.time_ref)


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
                  steps: int, late_trajectories: int = 0, paused: bool = False, error: str = "",
                  wall_stamp: Time | None = None, resets: int = 0) -> SimStats:
    """``stamp``: the simulation time of the report (its sim_t_s); ``wall_stamp``: the wall-clock time."""
    msg = SimStats(real_time_factor=float(rtf), target_real_time_factor=float(target_rtf), chunks=int(chunks),
                   late_chunks=int(late), sim_time_s=float(sim_t_s), solver_steps=int(steps),
                   late_trajectories=int(late_trajectories), paused=bool(paused), error=error,
                   resets=int(resets))
    msg.header.stamp = stamp
    if wall_stamp is not None:
        msg.wall_stamp = wall_stamp
    return msg


def speed_command_from_msg(msg: SpeedCommandMsg, default_rate_rpm_per_s: float) -> LibSpeedCommand:
    """A SpeedCommand message as the library's; a rate of 0 means ``default_rate_rpm_per_s``."""
    rate = default_rate_rpm_per_s if msg.rate_rpm_per_s == 0.0 else msg.rate_rpm_per_s
    return LibSpeedCommand(command=msg.command, target_rpm=msg.target_rpm, from_rpm=msg.from_rpm,
                           to_rpm=msg.to_rpm, rate_rpm_per_s=rate, duration_s=msg.duration_s,
                           profile=msg.profile, id=int(msg.id))


def speed_status_msg(stamp: Time, result: CommandResult, answer_to: int = 0) -> SpeedStatus:
    """``answer_to``: the id of the command this status answers (0 for a change of the active command)."""
    a = result.active
    msg = SpeedStatus(command_id=int(answer_to), active_id=int(a.command_id), active_command=a.command,
                      accepted=bool(result.accepted), reason=result.reason,
                      setpoint_rpm=float(a.setpoint_rpm))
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


def _nan_if_none(v: float | None) -> float:
    return math.nan if v is None else float(v)


def _none_if_nan(v: float) -> float | None:
    return None if math.isnan(v) else float(v)


def revolution_features_msg(f: Features) -> RevolutionFeatures:
    """One revolution's `Features` as a message: parallel arrays per probe, per plane and per line."""
    msg = RevolutionFeatures(revolution=int(f.revolution), t_start_s=float(f.t_start_s),
                             t_end_s=float(f.t_end_s), speed_rpm=float(f.speed_rpm))
    msg.header.stamp = time_msg(s_to_ns(f.t_end_s))
    msg.header.frame_id = FRAME
    pr = list(f.probes.items())
    msg.probe_names = [n for n, _ in pr]
    for field, attr in (("amp_1x_m", "amp_1x"), ("phase_1x_deg", "phase_1x_deg"), ("amp_2x_m", "amp_2x"),
                        ("phase_2x_deg", "phase_2x_deg"), ("pp_m", "pp"), ("dc_m", "dc")):
        setattr(msg, field, array.array("d", [getattr(p, attr) for _, p in pr]))
    pl = list(f.planes.items())
    msg.plane_names = [n for n, _ in pl]
    for field, attr in (("centerline_x_m", "centerline_x"), ("centerline_y_m", "centerline_y"),
                        ("max_radius_m", "max_radius"), ("rub_score", "rub_score")):
        setattr(msg, field, array.array("d", [getattr(p, attr) for _, p in pl]))
    lines = [(plane, ln) for plane, lns in f.lines.items() for ln in lns]
    msg.line_plane = [plane for plane, _ in lines]
    msg.line_order = array.array("d", [ln.order for _, ln in lines])
    msg.line_amplitude_m = array.array("d", [ln.amplitude for _, ln in lines])
    msg.line_direction = [ln.direction for _, ln in lines]
    return msg


def condition_event_msg(e: Event, active: bool) -> ConditionEvent:
    """An `Event` as published at its onset (``active``: clear_s NaN, stamp = onset) or at its clear
    (stamp = clear_s); None fields go out as NaN."""
    clear = math.nan if active or e.clear_s is None else float(e.clear_s)
    msg = ConditionEvent(condition=e.condition, probe=e.probe, onset_s=float(e.onset_s), clear_s=clear,
                         order=_nan_if_none(e.order), revolution=int(e.revolution),
                         value=_nan_if_none(e.value), detail=e.detail, active=bool(active))
    msg.header.stamp = time_msg(s_to_ns(e.onset_s if active else clear))
    msg.header.frame_id = FRAME
    return msg


def event_from_msg(msg: ConditionEvent) -> Event:
    """A ConditionEvent message as the library's `Event` (NaN fields as None)."""
    return Event(msg.condition, msg.probe, float(msg.onset_s), _none_if_nan(msg.clear_s),
                 _none_if_nan(msg.order), int(msg.revolution), _none_if_nan(msg.value), msg.detail)


_LEVELS = {"OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN, "ERROR": DiagnosticStatus.ERROR}


def diagnostic_array_msg(t_s: float, status: dict[str, dict[str, dict]],
                         details: dict[tuple[str, str], str] | None = None,
                         prefix: str = "rotor_rig") -> DiagnosticArray:
    """`Monitor.status()` as a DiagnosticArray: one DiagnosticStatus per plane (or source) and condition,
    named ``prefix/<plane>/<condition>``, hardware_id the plane, the values as key/value strings; the
    message is "OK", else the active event's detail from ``details[(plane, condition)]``."""
    msg = DiagnosticArray()
    msg.header.stamp = time_msg(s_to_ns(t_s))
    for where, conditions in status.items():
        for cond, st in conditions.items():
            level = st["level"]
            values = st.get("values", {})
            text = "OK" if level == "OK" else (details or {}).get((where, cond)) or f"{cond} active"
            text = " ".join(text.split())  # one line
            msg.status.append(DiagnosticStatus(
                level=_LEVELS[level], name=f"{prefix}/{where}/{cond}", hardware_id=where, message=text,
                values=[KeyValue(key=str(k), value=f"{v:.6g}" if isinstance(v, float) else str(v))
                        for k, v in values.items()]))
    return msg
