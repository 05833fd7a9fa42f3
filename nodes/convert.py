"""The one place that maps rotor_rig library dataclasses to and from rotor_rig_msgs (and standard types).

Each rig message has a pair ``<message>_to_msg(obj)`` / ``<message>_from_msg(msg)``; units are converted here
(the library is SI, the messages carry rpm where their field names say so).
"""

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
    FaultCommand,
    FaultEntry,
    FaultSchedule,
    FaultStatus,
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

from nodes import topics
from rotor_rig import probes as lib_probes
from rotor_rig import rig
from rotor_rig.diagnostics import Event, Features
from rotor_rig.faults import FaultEntry as LibFaultEntry
from rotor_rig.faults import FaultSchedule as LibFaultSchedule
from rotor_rig.forces.parameters import Unbalance
from rotor_rig.rig.live_faults import FaultAnswer, FaultRequest
from rotor_rig.speed import RPM
from rotor_rig.speed_command import CommandResult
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


def clock_to_msg(t_s: float) -> Clock:
    """A simulation time (s) as /clock."""
    return Clock(clock=time_msg(s_to_ns(t_s)))


def clock_from_msg(msg: Clock) -> float:
    """The simulation time (s) of a /clock message."""
    return stamp_s(msg.clock)


def probe_block_to_msg(block: lib_probes.ProbeBlock) -> ProbeBlock:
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


def keyphasor_to_msg(t_s: float) -> TimeReference:
    """A keyphasor instant (s) as /rig/keyphasor (stamp and time_ref both at the instant)."""
    stamp = time_msg(s_to_ns(t_s))
    msg = TimeReference(time_ref=stamp, source="keyphasor")
    msg.header.stamp = stamp
    return msg


def keyphasor_from_msg(msg: TimeReference) -> float:
    """The keyphasor instant (s) of a /rig/keyphasor message."""
    return stamp_s(msg.time_ref)


def speed_state_to_msg(state: rig.SpeedState) -> SpeedState:
    """A speed state as /rig/speed: rad/s to rpm, the phase wrapped to [0, 2π)."""
    msg = SpeedState(speed_rpm=float(state.speed_rad_s / RPM), setpoint_rpm=float(state.setpoint_rad_s / RPM),
                     acceleration_rpm_per_s=float(state.accel_rad_s2 / RPM),
                     phase_rad=float(math.fmod(state.phase_rad, 2 * math.pi)) % (2 * math.pi),
                     mode=state.mode,
                     trajectory_sequence=int(state.trajectory_sequence),
                     trajectory_applied_s=float(state.trajectory_applied_s))
    msg.header.stamp = time_msg(s_to_ns(state.t_s))
    msg.header.frame_id = FRAME
    return msg


def speed_state_from_msg(msg: SpeedState) -> rig.SpeedState:
    """A /rig/speed message as the library's (rpm to rad/s; the phase as sent, wrapped)."""
    return rig.SpeedState(t_s=stamp_s(msg.header.stamp), speed_rad_s=msg.speed_rpm * RPM,
                          accel_rad_s2=msg.acceleration_rpm_per_s * RPM, phase_rad=float(msg.phase_rad),
                          setpoint_rad_s=msg.setpoint_rpm * RPM, mode=msg.mode,
                          trajectory_sequence=int(msg.trajectory_sequence),
                          trajectory_applied_s=float(msg.trajectory_applied_s))


def ground_truth_to_msg(truth: rig.GroundTruth) -> GroundTruth:
    """Ground truth as /rig/ground_truth (rub maxima over the chunk; bearings, fault parameters and stator at
    its end; the fault fields stay 0 / empty where ``truth.faults`` is None)."""
    msg = GroundTruth()
    msg.header.stamp = time_msg(s_to_ns(truth.t_s))
    msg.header.frame_id = FRAME
    if truth.rub is not None:
        r = truth.rub
        msg.rub = [RubContact(node=int(r.node), in_contact=bool(r.in_contact),
                              normal_force_n=float(r.normal_force_n), penetration_m=float(r.penetration_m),
                              friction_torque_nm=float(r.friction_torque_nm))]
    msg.bearings = [BearingState(node=int(b.node), eccentricity_ratio=float(b.eccentricity_ratio),
                                 x_m=float(b.x_m), y_m=float(b.y_m)) for b in truth.bearings]
    f = truth.faults
    if f is not None:
        msg.stator_x_m, msg.stator_y_m = (float(v) for v in f.stator_xy_m)
        msg.stator_offset_x_m, msg.stator_offset_y_m = (float(v) for v in f.stator_offset_m)
        msg.rub_clearance_m, msg.rub_stiffness = float(f.rub_clearance_m), float(f.rub_stiffness)
        msg.rub_friction = float(f.rub_friction)
        msg.unbalance_nodes = array.array("i", [u.node for u in f.unbalances])
        msg.unbalance_moment_kg_m = array.array("d", [u.moment for u in f.unbalances])
        msg.unbalance_phase_rad = array.array("d", [u.phase_rad for u in f.unbalances])
        msg.preload_x_n = array.array("d", [fx for fx, _ in f.preloads_n])
        msg.preload_y_n = array.array("d", [fy for _, fy in f.preloads_n])
        msg.crack_element, msg.crack_stiffness_loss = int(f.crack_element), float(f.crack_loss)
    return msg


def ground_truth_from_msg(msg: GroundTruth) -> rig.GroundTruth:
    """A /rig/ground_truth message as the library's (the first rub node, None without one; the fault state
    None where the message has none: no unbalance entries, while every machine has two disks)."""
    rub = None
    if len(msg.rub):
        r = msg.rub[0]
        rub = rig.RubContact(int(r.node), bool(r.in_contact), float(r.normal_force_n), float(r.penetration_m),
                             float(r.friction_torque_nm))
    bearings = tuple(rig.BearingState(int(b.node), float(b.eccentricity_ratio), float(b.x_m), float(b.y_m))
                     for b in msg.bearings)
    if not len(msg.unbalance_nodes):
        return rig.GroundTruth(stamp_s(msg.header.stamp), rub, bearings)
    unbalances = tuple(Unbalance(int(n), float(m), float(p)) for n, m, p in zip(
        msg.unbalance_nodes, msg.unbalance_moment_kg_m, msg.unbalance_phase_rad, strict=True))
    faults = rig.FaultState(
        stator_xy_m=(float(msg.stator_x_m), float(msg.stator_y_m)),
        stator_offset_m=(float(msg.stator_offset_x_m), float(msg.stator_offset_y_m)),
        rub_clearance_m=float(msg.rub_clearance_m), rub_stiffness=float(msg.rub_stiffness),
        rub_friction=float(msg.rub_friction), unbalances=unbalances,
        preloads_n=tuple((float(x), float(y)) for x, y in zip(msg.preload_x_n, msg.preload_y_n, strict=True)),
        crack_element=int(msg.crack_element), crack_loss=float(msg.crack_stiffness_loss))
    return rig.GroundTruth(stamp_s(msg.header.stamp), rub, bearings, faults)


def rig_outputs_to_msgs(out: rig.RigOutputs) -> list[tuple[topics.Topic, object]]:
    """One chunk's outputs as (topic name, message), in publishing order: probes, keyphasor pulses, speed,
    ground truth, /clock last (a chunk without samples: /clock only)."""
    msgs: list[tuple[topics.Topic, object]] = []
    if out.block is not None:
        msgs.append((topics.PROBES, probe_block_to_msg(out.block)))
        msgs += [(topics.KEYPHASOR, keyphasor_to_msg(float(t))) for t in out.keyphasor_s]
        msgs.append((topics.SPEED, speed_state_to_msg(out.speed)))
        msgs.append((topics.GROUND_TRUTH, ground_truth_to_msg(out.truth)))
    msgs.append((topics.CLOCK, clock_to_msg(out.clock_s)))
    return msgs


def sim_stats_to_msg(stats: rig.RigStats, *, wall_stamp: Time | None = None,
                     stamp: Time | None = None) -> SimStats:
    """A run report as /rig/stats, stamped with the simulation time it reports (``stamp`` to override it);
    ``wall_stamp``: the wall-clock time of the report."""
    msg = SimStats(real_time_factor=float(stats.real_time_factor),
                   target_real_time_factor=float(stats.target_real_time_factor), chunks=int(stats.chunks),
                   late_chunks=int(stats.late_chunks), sim_time_s=float(stats.sim_t_s),
                   solver_steps=int(stats.solver_steps), late_trajectories=int(stats.late_trajectories),
                   paused=bool(stats.paused), error=stats.error, resets=int(stats.resets))
    msg.header.stamp = stamp if stamp is not None else time_msg(s_to_ns(stats.sim_t_s))
    if wall_stamp is not None:
        msg.wall_stamp = wall_stamp
    return msg


def sim_stats_from_msg(msg: SimStats) -> rig.RigStats:
    """A /rig/stats message as the library's (the wall stamp left out)."""
    return rig.RigStats(float(msg.sim_time_s), float(msg.real_time_factor),
                        float(msg.target_real_time_factor), int(msg.chunks), int(msg.late_chunks),
                        int(msg.solver_steps),
                        int(msg.late_trajectories), bool(msg.paused), msg.error, int(msg.resets))


def speed_command_from_msg(msg: SpeedCommandMsg, default_rate_rpm_per_s: float) -> LibSpeedCommand:
    """A SpeedCommand message as the library's; a rate of 0 means ``default_rate_rpm_per_s``."""
    rate = default_rate_rpm_per_s if msg.rate_rpm_per_s == 0.0 else msg.rate_rpm_per_s
    return LibSpeedCommand(command=msg.command, target_rpm=msg.target_rpm, from_rpm=msg.from_rpm,
                           to_rpm=msg.to_rpm, rate_rpm_per_s=rate, duration_s=msg.duration_s,
                           profile=msg.profile, id=int(msg.id))


def speed_status_to_msg(stamp: Time, result: CommandResult, answer_to: int = 0) -> SpeedStatus:
    """``answer_to``: the id of the command this status answers (0 for a change of the active command)."""
    a = result.active
    msg = SpeedStatus(command_id=int(answer_to), active_id=int(a.command_id), active_command=a.command,
                      accepted=bool(result.accepted), reason=result.reason,
                      setpoint_rpm=float(a.setpoint_rpm))
    msg.header.stamp = stamp
    return msg


def speed_trajectory_to_msg(traj: rig.SpeedTrajectory) -> SpeedTrajectory:
    """A trajectory as /rig/speed_trajectory, stamped when it was issued."""
    msg = SpeedTrajectory(sequence=int(traj.sequence), command_id=int(traj.command_id), command=traj.command,
                          mode=traj.mode, mode_end_s=float(traj.mode_end_s), start_s=float(traj.knots_t_s[0]),
                          t_s=array.array("d", traj.knots_t_s), speed_rpm=array.array("d", traj.knots_rpm))
    msg.header.stamp = time_msg(s_to_ns(traj.t_issued_s))
    return msg


def speed_trajectory_from_msg(msg: SpeedTrajectory) -> rig.SpeedTrajectory:
    """A /rig/speed_trajectory message as the library's (knots as sent, in rpm)."""
    return rig.SpeedTrajectory(sequence=int(msg.sequence), knots_t_s=tuple(msg.t_s),
                               knots_rpm=tuple(msg.speed_rpm), mode=msg.mode,
                               mode_end_s=float(msg.mode_end_s),
                               command_id=int(msg.command_id), command=msg.command,
                               t_issued_s=stamp_s(msg.header.stamp))


def fault_entry_to_msg(entry: LibFaultEntry) -> FaultEntry:
    return FaultEntry(t_s=float(entry.t_s), key=entry.key, value=float(entry.value),
                      ramp_s=float(entry.ramp_s))


def fault_entry_from_msg(msg: FaultEntry) -> LibFaultEntry:
    return LibFaultEntry(float(msg.t_s), msg.key, float(msg.value), float(msg.ramp_s))


def fault_command_to_msg(request: FaultRequest) -> FaultCommand:
    """A live fault request as /rig/fault_command."""
    return FaultCommand(key=request.key, value=float(request.value), ramp_s=float(request.ramp_s),
                        at_s=float(request.at_s), id=int(request.id))


def fault_command_from_msg(msg: FaultCommand) -> FaultRequest:
    """A /rig/fault_command message as the library's request (checked by `request_fault`, not here)."""
    return FaultRequest(key=msg.key, value=float(msg.value), ramp_s=float(msg.ramp_s), at_s=float(msg.at_s),
                        id=int(msg.id))


def fault_status_to_msg(answer: FaultAnswer, t_s: float) -> FaultStatus:
    """The answer to a fault command as /rig/fault_status, stamped ``t_s`` (the published time)."""
    msg = FaultStatus(command_id=int(answer.command_id), accepted=bool(answer.accepted), reason=answer.reason,
                      entry=fault_entry_to_msg(answer.entry), requested_s=float(answer.requested_s),
                      late_s=float(answer.late_s))
    msg.header.stamp = time_msg(s_to_ns(t_s))
    return msg


def fault_status_from_msg(msg: FaultStatus) -> FaultAnswer:
    return FaultAnswer(int(msg.command_id), bool(msg.accepted), msg.reason, fault_entry_from_msg(msg.entry),
                       float(msg.requested_s), float(msg.late_s))


def fault_schedule_to_msg(schedule: LibFaultSchedule, t_s: float, sequence: int, resets: int = 0
                          ) -> FaultSchedule:
    """The schedule in force as /rig/fault_schedule, issued at ``t_s`` (simulation time)."""
    msg = FaultSchedule(sequence=int(sequence), resets=int(resets),
                        entries=[fault_entry_to_msg(e) for e in schedule.entries])
    msg.header.stamp = time_msg(s_to_ns(t_s))
    return msg


def fault_schedule_from_msg(msg: FaultSchedule) -> LibFaultSchedule:
    """A /rig/fault_schedule message as the library's schedule (entries as sent, in their order)."""
    return LibFaultSchedule.of(fault_entry_from_msg(e) for e in msg.entries)


def _nan_if_none(v: float | None) -> float:
    return math.nan if v is None else float(v)


def _none_if_nan(v: float) -> float | None:
    return None if math.isnan(v) else float(v)


def revolution_features_to_msg(f: Features) -> RevolutionFeatures:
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


def condition_event_to_msg(e: Event, active: bool) -> ConditionEvent:
    """An `Event` as published at its onset (``active``: clear_s NaN, stamp = onset) or at its clear
    (stamp = clear_s); None fields go out as NaN."""
    clear = math.nan if active or e.clear_s is None else float(e.clear_s)
    msg = ConditionEvent(condition=e.condition, probe=e.probe, onset_s=float(e.onset_s), clear_s=clear,
                         order=_nan_if_none(e.order), revolution=int(e.revolution),
                         value=_nan_if_none(e.value), detail=e.detail, active=bool(active))
    msg.header.stamp = time_msg(s_to_ns(e.onset_s if active else clear))
    msg.header.frame_id = FRAME
    return msg


def condition_event_from_msg(msg: ConditionEvent) -> Event:
    """A ConditionEvent message as the library's `Event` (NaN fields as None)."""
    return Event(msg.condition, msg.probe, float(msg.onset_s), _none_if_nan(msg.clear_s),
                 _none_if_nan(msg.order), int(msg.revolution), _none_if_nan(msg.value), msg.detail)


_LEVELS = {"OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN, "ERROR": DiagnosticStatus.ERROR}


def diagnostic_array_to_msg(t_s: float, status: dict[str, dict[str, dict]],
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
