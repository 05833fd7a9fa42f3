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
change (strong, but only after ``n_on_change`` revolutions)
    ``harmonics``: the change of the 3X..8X vectors from the baseline (RMS over the harmonics, the larger of
    the two probes) relative to the baseline 1X, when at the baseline speed: a contact over part of each
    revolution clips the orbit, which writes itself into the higher harmonics (a partial rub against an
    offset stator or a closing gap, too light to reach the known gap or to leave non-synchronous content).
    2X is left out: a crack and a preload change it first.

score = max(strong..., harmonics, Σ clip(weak, 0, 1.5) / 2). The monitor raises ``rub`` when the score is
>= 1 for ``n_on`` revolutions (``n_on_change`` when only the change signatures reach it) and clears it after
``n_off`` revolutions below ``clear_score`` (hysteresis and delay).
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
    nonsync, fractional, reverse, truncation, change_1x, harmonics : float
        Thresholds of the signatures (see the module docstring).
    clear_score : float
        The alarm clears below this score (hysteresis).
    n_on, n_off : int
        Revolutions to raise and to clear.
    transient_1x : float
        A revolution whose 1X vector differs from the previous one's by more than this fraction is part of
        a transient (the free vibration after a step of the machine's state): until ``n_on`` steady
        revolutions have followed, ``nonsync``, ``fractional`` and ``reverse`` count as change signatures.
    n_on_change : int
        Revolutions to raise when only the change signatures (``truncation``, ``change_1x``) make the score:
        an unbalance change or a preload changes them too, and the machine detectors need this long to
        name it (`rotor_rig.diagnostics.detectors.rub.RubDetector.rebaseline`).
    baseline_revs : int
        Good revolutions at steady speed that make the 1X and truncation baseline.
    baseline_speed_tol : float
        Relative speed difference within which the baseline applies.
    baseline_settled : float
        The baseline is taken once the 1X amplitude over its window varies by less than this (std / mean)
        and the 1X vector and the harmonics no longer drift (`RubBaseline`).
    """

    radius_margin: float = 0.95
    nonsync: float = 0.25
    fractional: float = 0.1
    reverse: float = 0.1
    truncation: float = 0.1
    change_1x: float = 0.3
    harmonics: float = 0.02
    clear_score: float = 0.9
    n_on: int = 3
    n_off: int = 10
    transient_1x: float = 0.05
    n_on_change: int = 8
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
        self._h: list[np.ndarray] = []
        self.v1: complex | None = None
        self.ratio: float | None = None
        self.speed_rpm: float | None = None
        self.harmonics: np.ndarray | None = None  # (2, n) 3X.. vectors of the plane's two probes

    def update(self, v1: complex, ratio: float, speed_rpm: float, harmonics: np.ndarray | None = None
               ) -> None:
        """Collect one revolution until the baseline is set (only while the speed stays steady)."""
        if self.v1 is not None:
            return
        if self._speed and abs(speed_rpm / self._speed[0] - 1) > self.s.baseline_speed_tol:
            self._v, self._ratio, self._speed, self._h = [], [], [], []
        self._v.append(v1)
        self._ratio.append(ratio)
        self._speed.append(speed_rpm)
        self._h.append(np.zeros((2, 0), complex) if harmonics is None else np.asarray(harmonics))
        if len(self._v) >= self.s.baseline_revs:
            if not self._settled():
                del self._v[0], self._ratio[0], self._speed[0], self._h[0]  # still settling: slide on
                return
            self.v1 = complex(np.mean(self._v))
            self.ratio = float(np.median(self._ratio))
            self.speed_rpm = float(np.mean(self._speed))
            self.harmonics = np.mean(self._h, axis=0)

    def _settled(self) -> bool:
        """The window's 1X amplitude varies by less than ``baseline_settled`` (std / mean), and neither the
        1X vector nor the harmonics drift between its halves by a quarter of what their signatures call a
        change."""
        amp = np.abs(self._v)
        v1 = max(float(np.mean(amp)), 1e-12)
        if np.std(amp) > self.s.baseline_settled * v1:
            return False
        half = len(self._v) // 2
        if abs(np.mean(self._v[half:]) - np.mean(self._v[:half])) > 0.25 * self.s.change_1x * v1:
            return False
        h = np.asarray(self._h)
        if h.size:
            dh = np.sqrt(np.sum(np.abs(h[half:].mean(axis=0) - h[:half].mean(axis=0)) ** 2, axis=-1))
            if np.max(dh) > 0.25 * self.s.harmonics * v1:
                return False
        return True

    def applies(self, speed_rpm: float) -> bool:
        return self.speed_rpm is not None and abs(speed_rpm / self.speed_rpm - 1) <= self.s.baseline_speed_tol


def ellipse_semi_major(v_x: complex, v_y: complex) -> float:
    """Semi-major axis of the 1X orbit x = Re(v_x e^{iφ}), y = Re(v_y e^{iφ}) (forward + reverse radii)."""
    fwd = abs(v_x + 1j * v_y) / 2  # x + i y = fwd e^{iφ} + rev e^{−iφ}
    rev = abs(np.conj(v_x) + 1j * np.conj(v_y)) / 2
    return float(fwd + rev)


def rub_score(s: RubSettings, *, amp_1x: float, max_radius: float, gap: float | None, nonsync: float,
              fractional: float, reverse: float, shape_ratio: float, baseline: RubBaseline, v1: complex,
              speed_rpm: float, harmonics: np.ndarray | None = None) -> tuple[float, dict[str, float]]:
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
    harmonics : numpy.ndarray, optional
        Shape (2, n): the 3X.. vectors of the plane's two probes (m).
    """
    a1 = max(amp_1x, 1e-12)
    sig = {
        "radius": 0.0 if gap is None else max_radius / (s.radius_margin * gap),
        "nonsync": nonsync / a1 / s.nonsync,
        "fractional": fractional / a1 / s.fractional,
        "reverse": reverse / a1 / s.reverse,
        "truncation": 0.0,
        "change_1x": 0.0,
        "harmonics": 0.0,
    }
    if baseline.applies(speed_rpm):
        sig["truncation"] = max(0.0, baseline.ratio - shape_ratio) / s.truncation
        sig["change_1x"] = abs(v1 - baseline.v1) / max(abs(baseline.v1), 1e-12) / s.change_1x
        h0 = baseline.harmonics
        if harmonics is not None and h0 is not None and h0.shape == np.shape(harmonics) and h0.size:
            dh = float(np.max(np.sqrt(np.sum(np.abs(np.asarray(harmonics) - h0) ** 2, axis=1))))
            sig["harmonics"] = dh / max(abs(baseline.v1), 1e-12) / s.harmonics
    weak = sum(min(max(sig[k], 0.0), 1.5) for k in ("fractional", "reverse", "truncation", "change_1x")) / 2
    return max(sig["radius"], sig["nonsync"], sig["harmonics"], weak), sig
