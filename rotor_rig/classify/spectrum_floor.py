"""Broadband floor of an order spectrum, between its discrete lines (MODEL.md §12.5 step 2d).

A periodic or quasi-periodic response has a line spectrum: between the lines only window leakage and
numerical noise remain. A chaotic response adds a continuous (broadband) part. The floor is the median
amplitude of the bins away from every line and within the band the lines occupy (a smooth response has
almost nothing at high orders, chaotic or not, so a median over the whole spectrum would read the empty
high orders), compared with a reference noise floor. MODEL.md calls more than 20 dB above the numerical
noise floor a sign of chaos.

Measured with the Hann window of ``order_spectrum`` (systems of
``tests/validation/test_classifier_known_systems.py``): Ueda's chaotic Duffing oscillator has its floor about
40 dB below the 1X line; two incommensurate lines off the bins leak to about −100 dB over 64 revolutions
(−127 dB over 128); a period-1 Duffing response integrated at rtol = 1e-9 lies near −290 dB.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["NOISE_REL", "broadband_floor_db"]

NOISE_REL = 1e-5
"""Default reference floor relative to the strongest line (−100 dB): the Hann leakage floor between off-bin
quasi-periodic lines over 64 revolutions, so that a line spectrum scores about 0 dB or less and the Ueda
chaotic spectrum about +60 dB."""


def broadband_floor_db(orders: np.ndarray, amplitude: np.ndarray,
                       lines: Sequence[float] | Sequence[tuple[float, float]] | np.ndarray, *,
                       noise_floor: float | None = None, guard_bins: int = 3,
                       band: tuple[float, float] | None = None) -> float:
    """Level of the floor between the discrete lines, in dB above a reference noise floor.

    Parameters
    ----------
    orders : numpy.ndarray
        Evenly spaced orders (f / f_rot) of the spectrum, as from ``rotor_rig.signal.order_spectrum`` or
        ``full_spectrum``.
    amplitude : numpy.ndarray
        Amplitude at ``orders`` (any unit, e.g. m).
    lines : sequence
        The discrete lines, as orders or as (order, amplitude) pairs (the output of
        ``rotor_rig.signal.dominant_lines``). Bins within ``guard_bins`` of a line, and the DC bin, are left
        out of the floor.
    noise_floor : float, optional
        Reference level in the unit of ``amplitude``, e.g. the floor of a periodic run at the same
        tolerances. Default: :data:`NOISE_REL` times the largest amplitude outside DC.
    guard_bins : int
        Half-width of the excluded band around each line, in bins; 3 covers the Hann main lobe (±2 bins)
        and the interpolation offset of a line between bins.
    band : (float, float), optional
        Range of |order| over which the floor is taken (inclusive). Default: from 0 to the largest |order| of
        ``lines`` (the whole spectrum when ``lines`` is empty).

    Returns
    -------
    float
        20 log10(floor / reference), floor = median amplitude of the remaining bins (the median ignores the
        few weak lines that ``lines`` may have left out). A floor of exact zeros gives −inf.

    Raises
    ------
    ValueError
        If the arrays are mis-shaped or not finite, the orders are not evenly increasing, no bin is left
        in the band outside the lines, or the reference is not positive.
    """
    o = np.asarray(orders, dtype=float)
    a = np.asarray(amplitude, dtype=float)
    if o.ndim != 1 or o.shape != a.shape or len(o) < 3:
        raise ValueError(f"orders and amplitude must be 1-D of equal length >= 3, got {o.shape}, {a.shape}")
    if not (np.all(np.isfinite(o)) and np.all(np.isfinite(a))):
        raise ValueError("orders and amplitude must be finite (contains NaN or infinity)")
    step = float(o[1] - o[0])
    if not step > 0 or not np.allclose(np.diff(o), step, rtol=1e-6, atol=0.0):
        raise ValueError("orders must be evenly spaced and increasing")
    if int(guard_bins) != guard_bins or guard_bins < 0:
        raise ValueError(f"guard_bins must be an integer >= 0, got {guard_bins!r}")
    ln = np.asarray(lines, dtype=float).reshape(len(lines), -1)[:, 0] if len(lines) else np.zeros(0)
    if not np.all(np.isfinite(ln)):
        raise ValueError("line orders must be finite")
    dc = np.abs(o) < 0.5 * step
    if band is None:
        lo, hi = 0.0, (float(np.max(np.abs(ln))) if len(ln) else np.inf)
    else:
        lo, hi = float(band[0]), float(band[1])
    if not lo <= hi:
        raise ValueError(f"band must satisfy low <= high, got {band!r}")
    keep = ~dc & (np.abs(o) >= lo) & (np.abs(o) <= hi)
    half_width = (guard_bins + 0.5) * step  # the half bin absorbs rounding of an interpolated line order
    for order in ln:
        keep &= np.abs(o - order) > half_width
    if not np.any(keep):
        raise ValueError("no bins left in the band between the lines: widen the band or pass fewer lines")
    if noise_floor is None:
        noise_floor = NOISE_REL * float(np.max(a[~dc]))
    if not (np.isfinite(noise_floor) and noise_floor > 0):
        raise ValueError(f"the reference noise floor must be > 0, got {noise_floor!r} (all-zero spectrum?)")
    floor = float(np.median(a[keep]))
    return 20.0 * np.log10(floor / noise_floor) if floor > 0 else -np.inf
