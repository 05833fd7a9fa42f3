"""Rig messages, as `rotor_rig.bag.cdr` decodes them (dicts of fields), turned into library objects.

Each function takes one decoded message and returns what the library works with; the values are those
``nodes/convert.py`` gets from the same message through rclpy (the same floats, bit for bit), so a
recording read here and the live topics feed the monitor and the viewer the same numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from rotor_rig.diagnostics import Event
from rotor_rig.faults import FaultEntry, FaultSchedule
from rotor_rig.probes import ProbeBlock
from rotor_rig.rig.stats import RigStats

__all__ = ["EventMessage", "ScheduleReading", "SpeedReading", "TruthReading", "event_message",
           "fault_schedule", "keyphasor_s", "probe_block", "speed_reading", "stamp_ns", "stats",
           "truth_reading"]


@dataclass(frozen=True)
class SpeedReading:
    """One /rig/speed message: its stamp (s) and the speed it reports (rpm, as recorded).

    Not `rotor_rig.rig.SpeedState` (SI): the monitor and the view take rpm, and rpm -> rad/s -> rpm is not
    exact to the bit, so the recorded number is kept as it is."""

    t_s: float
    speed_rpm: float


@dataclass(frozen=True)
class TruthReading:
    """One /rig/ground_truth message, over its rub nodes: stamp (s, the chunk's end), any contact in the
    chunk, the largest normal force (N) and penetration (m); 0 where there is no rub node."""

    t_s: float
    in_contact: bool
    normal_force_n: float
    penetration_m: float


@dataclass(frozen=True)
class EventMessage:
    """One /rig/diagnostics/events message: the `Event` in the state it was published, and its ``active``
    flag (true at the onset, false at the clear)."""

    event: Event
    active: bool


@dataclass(frozen=True)
class ScheduleReading:
    """One /rig/fault_schedule message: when it was issued (s, simulation time), its ``sequence`` within the
    run, the run (``resets``: the simulator's /rig/reset count) and the schedule in force, entries at their
    applied times."""

    t_s: float
    sequence: int
    resets: int
    schedule: FaultSchedule


def stamp_ns(time: dict[str, Any]) -> int:
    """A decoded ``builtin_interfaces/Time`` as integer nanoseconds."""
    return int(time["sec"]) * 1_000_000_000 + int(time["nanosec"])


def _stamp_s(time: dict[str, Any]) -> float:
    return stamp_ns(time) / 1e9


def _none_if_nan(v: float) -> float | None:
    return None if math.isnan(v) else float(v)


def probe_block(msg: dict[str, Any]) -> ProbeBlock:
    """A /rig/probes message as a `ProbeBlock` (data an owned read-only copy, shape (channels, samples))."""
    n = int(msg["samples_per_channel"])
    data = np.array(msg["data"], dtype=np.float64).reshape(len(msg["channel_names"]), n)
    data.flags.writeable = False
    return ProbeBlock(stamp_ns(msg["header"]["stamp"]), float(msg["sample_rate_hz"]),
                      tuple(msg["channel_names"]), tuple(float(a) for a in msg["mounting_angles_deg"]),
                      tuple(int(k) for k in msg["nodes"]), msg["units"], data, int(msg["first_sample_index"]))


def keyphasor_s(msg: dict[str, Any]) -> float:
    """The keyphasor instant (s) of a /rig/keyphasor message (its ``time_ref``)."""
    return _stamp_s(msg["time_ref"])


def speed_reading(msg: dict[str, Any]) -> SpeedReading:
    return SpeedReading(_stamp_s(msg["header"]["stamp"]), float(msg["speed_rpm"]))


def truth_reading(msg: dict[str, Any]) -> TruthReading:
    rub = msg["rub"]
    return TruthReading(_stamp_s(msg["header"]["stamp"]), any(r["in_contact"] for r in rub),
                        max((r["normal_force_n"] for r in rub), default=0.0),
                        max((r["penetration_m"] for r in rub), default=0.0))


def stats(msg: dict[str, Any]) -> RigStats:
    """A /rig/stats message as `rotor_rig.rig.RigStats` (the wall stamp left out)."""
    return RigStats(float(msg["sim_time_s"]), float(msg["real_time_factor"]),
                    float(msg["target_real_time_factor"]), int(msg["chunks"]), int(msg["late_chunks"]),
                    int(msg["solver_steps"]), int(msg["late_trajectories"]), bool(msg["paused"]),
                    msg["error"], int(msg["resets"]))


def fault_schedule(msg: dict[str, Any]) -> ScheduleReading:
    """A /rig/fault_schedule message (entries in the order sent, which is time order)."""
    entries = [FaultEntry(float(e["t_s"]), e["key"], float(e["value"]), float(e["ramp_s"]))
               for e in msg["entries"]]
    return ScheduleReading(_stamp_s(msg["header"]["stamp"]), int(msg["sequence"]), int(msg["resets"]),
                           FaultSchedule.of(entries))


def event_message(msg: dict[str, Any]) -> EventMessage:
    """A /rig/diagnostics/events message (NaN fields as None)."""
    event = Event(condition=msg["condition"], probe=msg["probe"], onset_s=float(msg["onset_s"]),
                  clear_s=_none_if_nan(msg["clear_s"]), order=_none_if_nan(msg["order"]),
                  revolution=int(msg["revolution"]), value=_none_if_nan(msg["value"]), detail=msg["detail"])
    return EventMessage(event, bool(msg["active"]))
