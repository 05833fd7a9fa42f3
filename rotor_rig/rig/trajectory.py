"""`SpeedTrajectory`: a planned speed schedule as the speed-command node sends it to the simulator."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..speed import RPM, SpeedProfile


@dataclass(frozen=True)
class SpeedTrajectory:
    """One planned speed schedule (the /rig/speed_trajectory message as a library object).

    Attributes
    ----------
    sequence : int
        1, 2, ... per start of the speed-command node (and after each simulator reset).
    knots_t_s : tuple of float
        Knot times (s, simulation time), strictly increasing; ``knots_t_s[0]`` is the planned start.
    knots_rpm : tuple of float
        Knot speeds (rpm): the unit on the wire, kept so a trajectory round-trips bit for bit.
    mode : str
        Drive mode from the start until ``mode_end_s``: ``"idle"``, ``"hold"``, ``"ramp"``, ``"profile"``,
        ``"estop"``.
    mode_end_s : float
        When the command is done and the mode becomes ``"idle"`` (s); ``inf`` while open-ended.
    command_id : int
        Id of the speed command it carries out (0: the initial trajectory).
    command : str
        That command's word (``"goto"``, ``"runup"``, ...); ``""`` for the initial one.
    t_issued_s : float
        Simulation time at which it was issued (the message stamp).
    """

    sequence: int
    knots_t_s: tuple[float, ...]
    knots_rpm: tuple[float, ...]
    mode: str
    mode_end_s: float = math.inf
    command_id: int = 0
    command: str = ""
    t_issued_s: float = 0.0

    @property
    def start_s(self) -> float:
        """Planned start (s): the first knot's time."""
        return float(self.knots_t_s[0])

    def knots_omega(self) -> np.ndarray:
        """Knot speeds in rad/s."""
        return np.asarray(self.knots_rpm, dtype=float) * RPM

    def profile(self) -> SpeedProfile:
        """The trajectory as a profile from its start (phase 0 there): how a run starts on it."""
        return SpeedProfile.from_knots(list(self.knots_t_s), self.knots_omega())

    def mode_at(self, t_s: float, applied_s: float) -> str:
        """The drive mode at ``t_s`` when applied from ``applied_s`` (delayed by ``applied_s - start_s``)."""
        if t_s < applied_s:
            return "idle"  # not yet in force (the previous mode would do better, but it has ended by then)
        return self.mode if t_s < self.mode_end_s + (applied_s - self.start_s) else "idle"
