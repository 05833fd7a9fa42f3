"""The rub indicator of a plane: the signatures of `rotor_rig.diagnostics.rub` scored each revolution."""

from __future__ import annotations

import numpy as np

from ..events import Event, Latch
from ..rub import RubBaseline, RubSettings, rub_score
from .base import PlaneRevolution, latch_events

__all__ = ["HF_FROM", "NOISE_1X", "RubDetector"]

HF_FROM = 5
"""Harmonics above 5X count as impact / high-frequency content (index 5 = 6X)."""
NOISE_1X = 4.0
"""The rub ratios take the 1X as at least this many times the probes' noise floor (m, rms)."""


class RubDetector:
    """Condition ``rub`` of one plane.

    Parameters
    ----------
    plane : str
    settings : RubSettings
    gap_m : float or None
        Radial gap at the plane (m) for the ``radius`` signature; None when it has no known gap.

    Attributes
    ----------
    score : float
        The latest revolution's combined score (`rotor_rig.diagnostics.events.PlaneFeatures.rub_score`).
    """

    conditions = ("rub",)

    def __init__(self, plane: str, settings: RubSettings, gap_m: float | None) -> None:
        self.settings, self.gap_m = settings, gap_m
        self.baseline = RubBaseline(settings)
        self.latch = Latch("rub", plane, settings.n_on, settings.n_off)
        self.values: dict[str, dict[str, float]] = {"rub": {}}
        self.score = 0.0
        self._line_power = 0.0  # of the latest spectrum window before this revolution
        self._run = 0  # revolutions in a row with a score >= 1 ...
        self._run_alone = False  # ... of which one reached it on the rub-alone signatures
        self._floor = np.full(2, np.inf)  # smallest fit residual of each probe so far (m)
        self._prev_v1: complex | None = None
        self._steady = 0  # revolutions since the 1X last jumped (a transient)

    def update(self, revolution: PlaneRevolution) -> list[Event]:
        s, fit, w = self.settings, revolution.fit, revolution.window
        # What the synchronous fit leaves, less what the latest window's low-order lines (whirl, subharmonics:
        # reported on their own) account for and less the probes' noise floor (the quietest revolution so
        # far: white probe noise is no rub, and at slow roll it is larger than the 1X), plus the harmonics
        # above 5X.
        floor = self._floor = np.minimum(self._floor, fit.residual_rms[:2])
        nonsync = float(max(np.sqrt(max(fit.residual_rms[c] ** 2 - self._line_power - floor[c] ** 2, 0.0)
                                    + np.sum(fit.amp[c, HF_FROM:] ** 2) / 2) for c in (0, 1)))
        # Ratios to a 1X buried in the noise say nothing: the 1X counts as at least NOISE_1X x the floor.
        amp_1x = max(float(max(fit.amp[0, 0], fit.amp[1, 0])), NOISE_1X * float(np.max(floor)))
        v1 = complex(fit.vector[0, 0])
        rpm = revolution.speed_rpm
        score, sig = rub_score(s, amp_1x=amp_1x,
                               max_radius=revolution.max_radius, gap=self.gap_m, nonsync=nonsync,
                               fractional=0.0 if w is None else w.fractional_amp,
                               reverse=0.0 if w is None else w.reverse_amp,
                               shape_ratio=revolution.shape_ratio, baseline=self.baseline, v1=v1,
                               speed_rpm=rpm, harmonics=fit.vector[:2, 2:])
        self.baseline.update(v1, revolution.shape_ratio, rpm, fit.vector[:2, 2:])
        detail = "rub signatures: " + ", ".join(f"{k} {v:.2f}" for k, v in sig.items() if v >= 0.5)
        # A score reached only through the change signatures (1X vector, orbit shape, harmonics against the
        # baseline) is what an unbalance change or a preload gives too: it must last `n_on_change`
        # revolutions, time for the machine detectors to name such a change (which takes the baseline
        # again, `rebaseline`).
        # The non-synchronous content of a transient (the free vibration after a step of the machine's
        # state) is no rub by itself: while the 1X is still jumping, only the orbit radius counts alone.
        prev, self._prev_v1 = self._prev_v1, v1
        jump = prev is not None and abs(v1 - prev) > s.transient_1x * max(abs(prev), 1e-12)
        self._steady = 0 if jump else self._steady + 1
        alone = sig["radius"]
        if self._steady > s.n_on:
            alone = max(alone, sig["nonsync"],
                        (min(max(sig["fractional"], 0.0), 1.5) + min(max(sig["reverse"], 0.0), 1.5)) / 2)
        if score >= 1.0:
            self._run += 1
            self._run_alone = self._run_alone or alone >= 1.0
        else:
            self._run, self._run_alone = 0, False
        # A run on the change signatures alone starts raising n_on_change - n_on revolutions into the
        # evidence, so that its onset plus n_on is still the revolution that decides.
        enough = self._run_alone or self._run >= s.n_on_change - s.n_on + 1
        raised, cleared = self.latch.update(score >= 1.0 and enough, score < s.clear_score,
                                            revolution.t_open_s, revolution.revolution, value=score,
                                            detail=detail)
        out = latch_events((raised, cleared))
        self.values["rub"] = {"score": score, **sig}
        self.score = score
        if w is not None:
            self._line_power = w.line_power
        return out

    def reset(self) -> None:
        """The baseline is the machine's, not the run's; the 1X of the next revolution has no predecessor."""
        self._prev_v1 = None

    def rebaseline(self) -> None:
        """Another condition (an unbalance change, a preload, a crack) changed the machine's 1X and orbit
        shape: take the baseline again, unless rub is raised."""
        if not self.latch.active:
            self.baseline = RubBaseline(self.settings)
            self._run, self._run_alone = 0, False
            self.latch.update(False, False, 0.0, -1)  # a raising run in progress ends

    def active(self, condition: str) -> bool:
        return self.latch.active

