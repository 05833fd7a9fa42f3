"""Resonance (critical speed) from the 1X vector against speed on a run-up or coast-down.

Passing a lightly damped mode, the 1X amplitude peaks and the 1X phase lag grows by about 180° across the
peak, about 90° of it by the peak (Bently & Hatch, *Fundamentals of Rotating Machinery Diagnostics*, 2002).
The amplification factor follows the half-power method of API RP 684: Q = N_c / (N_2 − N_1), where N_1, N_2
are the speeds at which the amplitude is the peak's 1/√2; for a single mode Q ≈ 1 / (2ζ).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Resonance", "find_resonance"]


@dataclass(frozen=True)
class Resonance:
    """A 1X resonance passed on a speed sweep.

    Attributes
    ----------
    critical_rpm : float
        Speed of the 1X amplitude peak (parabola through the three largest points): API 684's critical speed,
        which for an unbalance response lies at ω_n / √(1 − 2ζ²), above the undamped natural frequency.
    phase_90_rpm : float or None
        Speed where the phase lag is halfway between its values at the ends of the sweep (the 90° point,
        ω_n for an unbalance response, up to the phase already gained at the ends); None unless the sweep
        covers at least 150° of phase change.
    peak_amplitude : float
        1X amplitude there (unit of the signal).
    n1_rpm, n2_rpm : float
        Half-power speeds below and above the peak.
    q : float
        Amplification factor N_c / (N_2 − N_1).
    phase_change_deg : float
        Phase-lag change across [N_1, N_2] in the sweep's direction (about 90° for a single mode).
    phase_change_total_deg : float
        Phase-lag change over the whole sweep (about 180° across a single mode).
    peak_index : int
        Index of the largest point in the input arrays.
    """

    critical_rpm: float
    peak_amplitude: float
    n1_rpm: float
    n2_rpm: float
    q: float
    phase_change_deg: float
    phase_change_total_deg: float
    peak_index: int
    phase_90_rpm: float | None = None


def _crossing(s: np.ndarray, a: np.ndarray, level: float, i: int, step: int) -> float | None:
    """Speed where ``a`` falls below ``level`` walking from index i by ``step``, linearly interpolated."""
    j = i
    while 0 <= j + step < len(a):
        if a[j + step] < level:
            f = (a[j] - level) / (a[j] - a[j + step])
            return float(s[j] + f * (s[j + step] - s[j]))
        j += step
    return None


def find_resonance(speed_rpm: np.ndarray, amplitude: np.ndarray, phase_deg: np.ndarray, *,
                   min_q: float = 2.0, min_phase_change_deg: float = 45.0) -> Resonance | None:
    """The largest 1X resonance in a monotonic sweep, or None if there is none with both half-power points.

    Parameters
    ----------
    speed_rpm : numpy.ndarray
        Per-revolution speed (rpm), monotonic (run-up or coast-down).
    amplitude : numpy.ndarray
        1X amplitude at each revolution (any unit).
    phase_deg : numpy.ndarray
        1X phase lag at each revolution (deg, Bently convention); unwrapped here.
    min_q : float
        Peaks flatter than this are not called resonances (API 684 treats Q < 2.5 as critically damped).
    min_phase_change_deg : float
        The phase must change by at least this much between the half-power points.

    Returns
    -------
    Resonance or None
    """
    s = np.asarray(speed_rpm, dtype=float)
    a = np.asarray(amplitude, dtype=float)
    p = np.unwrap(np.radians(np.asarray(phase_deg, dtype=float)))
    if s.size < 5 or not (np.all(np.diff(s) > 0) or np.all(np.diff(s) < 0)):
        return None
    i = int(np.argmax(a))
    if i == 0 or i == len(a) - 1:
        return None
    level = a[i] / np.sqrt(2.0)
    lo, hi = _crossing(s, a, level, i, -1), _crossing(s, a, level, i, +1)
    if lo is None or hi is None:
        return None
    n1, n2 = min(lo, hi), max(lo, hi)
    # Vertex of the parabola through the three points around the peak (in speed).
    x0, x1, x2 = s[i - 1:i + 2]
    y0, y1, y2 = a[i - 1:i + 2]
    den = (x0 - x1) * (x0 - x2) * (x1 - x2)
    A = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den
    B = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / den
    nc = float(-B / (2 * A)) if A < 0 else float(x1)
    if not min(x0, x2) <= nc <= max(x0, x2):
        nc = float(x1)
    q = nc / (n2 - n1)
    band = (s >= n1) & (s <= n2)
    dphi = float(np.degrees(p[band][-1] - p[band][0])) if band.sum() >= 2 else 0.0
    if q < min_q or abs(dphi) < min_phase_change_deg:
        return None
    total = float(np.degrees(p[-1] - p[0]))
    n90 = None
    if abs(total) >= 150.0:
        rel = np.degrees(p - p[0]) * np.sign(total)
        half = abs(total) / 2
        j = int(np.argmax(rel >= half))
        if j > 0:
            f = (half - rel[j - 1]) / (rel[j] - rel[j - 1])
            n90 = float(s[j - 1] + f * (s[j] - s[j - 1]))
    return Resonance(nc, float(a[i]), n1, n2, q, dphi, total, i, n90)
