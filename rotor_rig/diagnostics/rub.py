"""Rub indicator of one measurement plane: known rub signatures combined into one score per revolution.

Signatures as the diagnostics literature lists them (Muszynska, *Rotordynamics*, 2005; Bently & Hatch,
*Fundamentals of Rotating Machinery Diagnostics*, 2002), each normalised by its threshold so that 1 means
"at the threshold":

strong (any one alone is enough)
    ``radius``: largest orbit radius over the revolution against the plane's known radial gap (the stator
    or seal clearance, a machine dimension, not a measurement of contact): ``r_max / (margin · gap)``.
    Full annular rub leaves the orbit round and synchronous, so this is the one signature it shows;
    ``nonsync``: what the synchronous fit leaves, less the energy of the latest window's low-order
    non-harmonic lines (oil whirl and subharmonics, reported on their own), plus the harmonics above 5X
    (impacts, rattling), relative to 1X.
weak (two at threshold are needed)
    ``fractional``: fractional lines (½X, ⅓X, ...) relative to 1X, from the latest spectrum window;
    ``reverse``: reverse-whirl non-harmonic lines, in excess of the forward line at the same order (an
    elliptical forward whirl has a smaller reverse image), relative to 1X (friction drives backward whirl);
    ``truncation``: orbit flattening, the drop of (max radius about the centre) / (1X ellipse semi-major axis)
    below its baseline;
    ``change_1x``: |V1 − V1_baseline| / |V1_baseline| of the 1X vector, when at the baseline speed.

score = max(strong..., Σ clip(weak, 0, 1.5) / 2). The monitor raises ``rub`` when the score is >= 1 for
``n_on`` revolutions and clears it after ``n_off`` revolutions below ``clear_score`` (hysteresis and delay).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["RubBaseline", "RubSettings", "ellipse_semi_major", "rub_score"]


@dataclass(frozen=True)
class RubSettings:
    """Thresholds of the rub indicator (each ratio is dimensionless).

    Attributes
    ----------
    radius_margin : float
        ``radius`` reaches 1 at this fraction of the gap.
    nonsync, fractional, reverse, truncation, change_1x : float
        Thresholds of the signatures (see the module docstring).
    clear_score : float
        The alarm clears below this score (hysteresis).
    n_on, n_off : int
        Revolutions to raise and to clear.
    baseline_revs : int
        Good revolutions at steady speed that make the 1X and truncation baseline.
    baseline_speed_tol : float
        Relative speed difference within which the baseline applies.
    baseline_settled : float
        The baseline is taken once the 1X amplitude over its window varies by less than this (std / mean).
    """

    radius_margin: float = 0.95
    nonsync: float = 0.25
    fractional: float = 0.1
    reverse: float = 0.1
    truncation: float = 0.1
    change_1x: float = 0.3
    clear_score: float = 0.9
    n_on: int = 3
    n_off: int = 10
    baseline_revs: int = 16
    baseline_speed_tol: float = 0.02
    baseline_settled: float = 0.02


class RubBaseline:
    """1X vector and orbit-shape ratio of the first steady revolutions of a plane."""

    def __init__(self, settings: RubSettings) -> None:
        self.s = settings
        self._v: list[complex] = []
        self._ratio: list[float] = []
        self._speed: list[float] = []
        self.v1: complex | None = None
        self.ratio: float | None = None
        self.speed_rpm: float | None = None

    def update(self, v1: complex, ratio: float, speed_rpm: float) -> None:
        """Collect one revolution until the baseline is set (only while the speed stays steady)."""
        if self.v1 is not None:
            return
        if self._speed and abs(speed_rpm / self._speed[0] - 1) > self.s.baseline_speed_tol:
            self._v, self._ratio, self._speed = [], [], []
        self._v.append(v1)
        self._ratio.append(ratio)
        self._speed.append(speed_rpm)
        if len(self._v) >= self.s.baseline_revs:
            amp = np.abs(self._v)
            if np.std(amp) > self.s.baseline_settled * np.mean(amp):
                del self._v[0], self._ratio[0], self._speed[0]  # still settling: slide the window on
                return
            self.v1 = complex(np.mean(self._v))
            self.ratio = float(np.median(self._ratio))
            self.speed_rpm = float(np.mean(self._speed))

    def applies(self, speed_rpm: float) -> bool:
        return self.speed_rpm is not None and abs(speed_rpm / self.speed_rpm - 1) <= self.s.baseline_speed_tol


def ellipse_semi_major(v_x: complex, v_y: complex) -> float:
    """Semi-major axis of the 1X orbit x = Re(v_x e^{iφ}), y = Re(v_y e^{iφ}) (forward + reverse radii)."""
    fwd = abs(v_x + 1j * v_y) / 2  # x + i y = fwd e^{iφ} + rev e^{−iφ}
    rev = abs(np.conj(v_x) + 1j * np.conj(v_y)) / 2
    return float(fwd + rev)


def rub_score(s: RubSettings, *, amp_1x: float, max_radius: float, gap: float | None, nonsync: float,
              fractional: float, reverse: float, shape_ratio: float, baseline: RubBaseline, v1: complex,
              speed_rpm: float) -> tuple[float, dict[str, float]]:
    """Combined score of one revolution and the normalised signatures.

    Parameters
    ----------
    amp_1x : float
        1X amplitude of the plane (m); with none measurable (< 1e-12 m) the ratios are 0.
    max_radius : float
        Largest orbit radius over the revolution (m).
    gap : float or None
        Radial gap at the plane (m); None when the plane has no known gap.
    nonsync : float
        Non-synchronous (less the known low-order lines) plus > 5X RMS content (m).
    fractional, reverse : float
        Fractional / excess reverse non-harmonic line amplitude (m) from the latest spectrum window.
    shape_ratio : float
        Max radius about the orbit centre / 1X ellipse semi-major axis.
    baseline : RubBaseline
    v1 : complex
        1X vector of the plane's X probe (m).
    speed_rpm : float
    """
    a1 = max(amp_1x, 1e-12)
    sig = {
        "radius": 0.0 if gap is None else max_radius / (s.radius_margin * gap),
        "nonsync": nonsync / a1 / s.nonsync,
        "fractional": fractional / a1 / s.fractional,
        "reverse": reverse / a1 / s.reverse,
        "truncation": 0.0,
        "change_1x": 0.0,
    }
    if baseline.applies(speed_rpm):
        sig["truncation"] = max(0.0, baseline.ratio - shape_ratio) / s.truncation
        sig["change_1x"] = abs(v1 - baseline.v1) / max(abs(baseline.v1), 1e-12) / s.change_1x
    weak = sum(min(max(sig[k], 0.0), 1.5) for k in ("fractional", "reverse", "truncation", "change_1x")) / 2
    return max(sig["radius"], sig["nonsync"], weak), sig
