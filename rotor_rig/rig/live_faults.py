"""Live fault commands on a running `RigRunner`: checked, timed a lead ahead, and answered.

A live command names a run-time fault key, its new value, a ramp time and when to act (`FaultRequest`).
`request_fault` checks it (the key schedulable, the numbers finite and in range, the value in the key's
range), sets its time and adds it to the runner's schedule (`RigRunner.add_fault`). Asked "as soon as
possible" (``at_s`` <= 0), it acts ``lead_s`` after the time the runner has published, as a speed command
acts ``lead_s`` after the speed node's clock: the lead exceeds the runner's lookahead, so the entry lands
ahead of the integrator and the run is the same whenever the command arrived. An entry the integrator has
passed acts from `Simulator.earliest_change_s`, reported as late. Either way the schedule in force
(`RigRunner.faults`) holds the entry at the time it was applied, and reproduces the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ConfigError
from ..faults import FaultEntry, check_schedulable
from ..faults.schedule import MAX_TIME_S
from .runner import RigRunner

__all__ = ["DEFAULT_FAULT_LEAD_S", "FaultAnswer", "FaultRequest", "request_fault"]

DEFAULT_FAULT_LEAD_S = 0.25  # as the speed node's lead_s: more than the lookahead (11 chunks of 10 ms)


@dataclass(frozen=True)
class FaultRequest:
    """A live fault command: from ``at_s`` (s; <= 0: as soon as possible) ``key`` goes to ``value``, in
    ``ramp_s`` seconds (0: a step); ``id`` is the sender's, echoed in the answer."""

    key: str
    value: float
    ramp_s: float = 0.0
    at_s: float = 0.0
    id: int = 0


@dataclass(frozen=True)
class FaultAnswer:
    """The answer to a `FaultRequest`.

    Attributes
    ----------
    command_id : int
        The request's ``id``.
    accepted : bool
    reason : str
        Why it was refused (one line naming the key or field and what is valid), "" when accepted.
    entry : FaultEntry
        The entry as scheduled, ``t_s`` its applied time (refused: as it would have been).
    requested_s : float
        The time it asked for (s): ``at_s``, or the published time plus the lead.
    late_s : float
        How much later than ``requested_s`` it acts (s): the integrator had passed it; 0 on time.
    """

    command_id: int
    accepted: bool
    reason: str
    entry: FaultEntry
    requested_s: float
    late_s: float = 0.0


def request_fault(runner: RigRunner, request: FaultRequest, lead_s: float = DEFAULT_FAULT_LEAD_S
                  ) -> FaultAnswer:
    """Check ``request``, time it and add it to ``runner``'s schedule (module docstring).

    An entry asked as soon as possible acts at the first output sample instant at or after the runner's
    published time plus ``lead_s``.
    """
    requested = float(request.at_s)
    entry = FaultEntry(requested, request.key, float(request.value), float(request.ramp_s))
    try:
        _check(request)
        if not runner.started:
            return FaultAnswer(request.id, False, "no run yet: the simulator waits for its initial speed "
                                                  "trajectory", entry, requested)
        if requested <= 0.0:
            fs = runner.sim.fs_hz
            requested = math.ceil((runner.t_published_s + lead_s) * fs - 1e-6) / fs
            entry = FaultEntry(requested, entry.key, entry.value, entry.ramp_s)
    except ConfigError as e:
        return FaultAnswer(request.id, False, str(e), entry, requested)
    splice = runner.add_fault(entry)
    return FaultAnswer(request.id, not splice.rejected, splice.rejected, splice.entry, requested,
                       splice.late_s)


def _check(request: FaultRequest) -> None:
    """The request's own numbers and key; the value's range is the configuration's (`RigRunner.add_fault`)."""
    check_schedulable(request.key, request.value)
    if not math.isfinite(request.value):
        raise ConfigError(request.key, request.value, "a finite number (a fault value)")
    if not (math.isfinite(request.ramp_s) and 0.0 <= request.ramp_s <= MAX_TIME_S):
        raise ConfigError("ramp_s", request.ramp_s, f"a ramp time in [0, {MAX_TIME_S:g}] s (0: a step)")
    if not (math.isfinite(request.at_s) and request.at_s <= MAX_TIME_S):
        raise ConfigError("at_s", request.at_s, f"a simulation time <= {MAX_TIME_S:g} s (0 or less: as soon "
                                                "as possible)")
