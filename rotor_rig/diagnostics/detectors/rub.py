"""The rub indicator of a plane: the signatures of `rotor_rig.diagnostics.rub` scored each revolution."""

from __future__ import annotations

import numpy as np

from ..events import Event, Latch
from ..rub import RubBaseline, RubSettings, rub_score
from .base import PlaneRevolution, latch_events

__all__ = ["HF_FROM", "RubDetector"]

HF_FROM = 5
"""Harmonics above 5X count as impact / high-frequency content (index 5 = 6X)."""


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

    def update(self, revolution: PlaneRevolution) -> list[Event]:
        s, fit, w = self.settings, revolution.fit, revolution.window
        # What the synchronous fit leaves, less what the latest window's low-order lines (whirl, subharmonics:
        # reported on their own) account for, plus the harmonics above 5X.
        nonsync = float(max(np.sqrt(max(fit.residual_rms[c] ** 2 - self._line_power, 0.0)
                                    + np.sum(fit.amp[c, HF_FROM:] ** 2) / 2) for c in (0, 1)))
        v1 = complex(fit.vector[0, 0])
        rpm = revolution.speed_rpm
        score, sig = rub_score(s, amp_1x=float(max(fit.amp[0, 0], fit.amp[1, 0])),
                               max_radius=revolution.max_radius, gap=self.gap_m, nonsync=nonsync,
                               fractional=0.0 if w is None else w.fractional_amp,
                               reverse=0.0 if w is None else w.reverse_amp,
                               shape_ratio=revolution.shape_ratio, baseline=self.baseline, v1=v1,
                               speed_rpm=rpm)
        self.baseline.update(v1, revolution.shape_ratio, rpm)
        detail = "rub signatures: " + ", ".join(f"{k} {v:.2f}" for k, v in sig.items() if v >= 0.5)
        out = latch_events(self.latch.update(score >= 1.0, score < s.clear_score, revolution.t_open_s,
                                             revolution.revolution, value=score, detail=detail))
        self.values["rub"] = {"score": score, **sig}
        self.score = score
        if w is not None:
            self._line_power = w.line_power
        return out

    def reset(self) -> None:
        """Nothing to forget: the baseline is the machine's, not the run's."""

    def active(self, condition: str) -> bool:
        return self.latch.active

