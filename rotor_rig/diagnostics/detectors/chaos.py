"""Chaotic motion of a plane at steady speed: the motion classifier `rotor_rig.classify.classify` over the
last revolutions' Poincaré section points (the shaft position at each opening keyphasor instant)."""

from __future__ import annotations

from collections import deque

import numpy as np

from ...classify import classify
from ..events import Event, Latch
from .base import PlaneRevolution, latch_events

__all__ = ["NOISE_TOL", "ChaosDetector"]

NOISE_TOL = 8.0
"""The period test's tolerance is at least this many times the probes' noise floor (m, rms): a section
point is one sample, so white probe noise σ scatters the distance between two points of a periodic
section as a Rayleigh variable of scale σ√2, and the test takes the largest of the window's distances
(about 4.4σ over 128 points; 8σ is passed once in about 10⁵ windows)."""


class ChaosDetector:
    """Condition ``chaos`` of one plane: raised after two chaotic windows in a row, cleared after two
    that are not.

    Parameters
    ----------
    plane : str
    revs, every : int
        Section points per window, and the period of the test (good revolutions).
    tol_rel : float
        Period test tolerance relative to the orbit (at least `NOISE_TOL` times the probes' noise floor, the
        smallest fit residual seen).
    speed_tol : float
        The test runs only when the speed varies less than this (relative) over the window.
    settling : float
        Nor when the mean step between section points in the window's second half is below this fraction of
        the first half's (a transient settling).
    """

    conditions = ("chaos",)

    def __init__(self, plane: str, *, revs: int, every: int, tol_rel: float, speed_tol: float,
                 settling: float) -> None:
        self.revs, self.every = int(revs), int(every)
        self.tol_rel, self.speed_tol, self.settling = tol_rel, speed_tol, settling
        self.points: deque[np.ndarray] = deque(maxlen=self.revs)
        self.speeds: deque[float] = deque(maxlen=self.revs)
        self.extent: deque[float] = deque(maxlen=self.revs)
        self.latch = Latch("chaos", plane, 2, 2)
        self.values: dict[str, dict[str, float]] = {"chaos": {}}
        self._floor = np.inf  # the quietest revolution's fit residual so far (m): the probes' noise

    def update(self, revolution: PlaneRevolution) -> list[Event]:
        self.points.append(revolution.section_point)
        self.speeds.append(revolution.speed_rpm)
        self.extent.append(revolution.orbit_extent)
        self._floor = min(self._floor, float(np.max(revolution.fit.residual_rms[:2])))
        n = revolution.good_revolutions
        if n < self.revs or n % self.every:
            return []
        sp = np.asarray(self.speeds)
        if np.ptp(sp) > self.speed_tol * sp.mean():
            return []
        pts = np.asarray(self.points)
        step = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        half = len(step) // 2
        if np.mean(step[half:]) < self.settling * np.mean(step[:half]):
            self.values["chaos"] = {"settling": 1.0}
            return []  # a decaying transient (the section converging) is neither periodic yet nor chaotic
        extent = float(np.median(self.extent))
        tol_rel = max(self.tol_rel, NOISE_TOL * self._floor / max(extent, 1e-12))
        try:
            res = classify(pts, tol_rel=tol_rel, orbit_extent=extent)
        except ValueError:  # degenerate section (e.g. a shaft at rest): nothing to say
            return []
        chaotic = res.motion == "chaotic"
        out = latch_events(self.latch.update(chaotic, not chaotic, revolution.t_open_s, revolution.revolution,
                                             value=res.K, detail=res.motion))
        self.values["chaos"] = {"K": float("nan") if res.K is None else res.K,
                                "period": float(res.period or 0)}
        return out

    def reset(self) -> None:
        """The section points must be consecutive revolutions: start the window over."""
        self.points.clear()
        self.speeds.clear()
        self.extent.clear()

    def active(self, condition: str) -> bool:
        return self.latch.active
