"""1X resonances of a plane on a speed sweep: `rotor_rig.diagnostics.resonance.find_resonance` over the
revolutions of the current monotonic sweep, reported once the speed has left the half-power band."""

from __future__ import annotations

import numpy as np

from ..events import Event
from ..resonance import find_resonance
from .base import PlaneRevolution

__all__ = ["ResonanceDetector"]

MAX_SWEEP_REVS = 20_000
"""Revolutions of a sweep kept (the oldest go first)."""


class ResonanceDetector:
    """Condition ``resonance`` of one plane: an event with its onset (entry into the half-power band) and its
    clear (exit) at once, never active.

    Parameters
    ----------
    plane : str
    every : int
        Revolutions (by index) between two searches.
    """

    conditions = ("resonance",)

    def __init__(self, plane: str, *, every: int) -> None:
        self.plane, self.every = plane, int(every)
        self.sweep: list[tuple[float, float, float, float, int]] = []  # rpm, 1X amp, 1X lag, t_open, rev
        self.direction = 0  # +1 run-up, -1 coast-down, 0 not yet known
        self.reported: list[float] = []  # critical speeds reported on this sweep (rpm)
        self.values: dict[str, dict[str, float]] = {"resonance": {}}

    def update(self, revolution: PlaneRevolution) -> list[Event]:
        rpm, rev, t_open = revolution.speed_rpm, revolution.revolution, revolution.t_open_s
        amp, phase_deg = float(revolution.fit.amp[0, 0]), float(revolution.fit.phase_deg[0, 0])
        if self.sweep:
            d = rpm - self.sweep[-1][0]
            step = 1 if d > 1e-9 * rpm else -1 if d < -1e-9 * rpm else 0
            if step == 0 or (self.direction and step != self.direction):
                self.sweep, self.direction, self.reported = [], 0, []
            else:
                self.direction = step
        self.sweep.append((rpm, amp, phase_deg, t_open, rev))
        if len(self.sweep) > MAX_SWEEP_REVS:
            del self.sweep[:len(self.sweep) - MAX_SWEEP_REVS]
        if len(self.sweep) < 10 or rev % self.every:
            return []
        s, a, ph, ts, rv = (np.asarray(c) for c in zip(*self.sweep, strict=True))
        r = find_resonance(s, a, ph)
        if r is None or any(abs(r.critical_rpm / c - 1) < 0.02 for c in self.reported):
            return []
        far = r.n2_rpm if self.direction > 0 else r.n1_rpm
        if (rpm - far) * self.direction <= 0:
            return []  # still inside the half-power band
        order = np.argsort(s)
        near = r.n1_rpm if self.direction > 0 else r.n2_rpm
        t_in, t_out = float(np.interp(near, s[order], ts[order])), float(np.interp(far, s[order], ts[order]))
        self.reported.append(r.critical_rpm)
        k = int(np.argmin(np.abs(ts - t_in)))
        self.values["resonance"] = {"critical_rpm": r.critical_rpm, "q": r.q, "n1_rpm": r.n1_rpm,
                                    "n2_rpm": r.n2_rpm, "phase_change_deg": r.phase_change_deg}
        return [Event(condition="resonance", probe=self.plane, onset_s=t_in, clear_s=t_out, order=1.0,
                      revolution=int(rv[k]), value=r.critical_rpm,
                      detail=f"critical {r.critical_rpm:.0f} rpm, Q {r.q:.1f}, phase change "
                             f"{r.phase_change_deg:.0f} deg")]

    def reset(self) -> None:
        """Nothing to forget: a sweep ends on its own when the speed stops changing one way."""

    def active(self, condition: str) -> bool:
        return False
