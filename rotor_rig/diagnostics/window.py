"""The spectrum window of a plane: the full spectrum of its last revolutions and the lines found in it.

Every ``spectrum_every`` good revolutions the monitor joins the plane's last ``spectrum_revs`` revolutions,
resampled uniformly in phase, into one orbit and takes its full spectrum (`rotor_rig.signal.spectrum`). The
lines that are not harmonics of the running speed feed two detectors: the fractional lines and oil whirl
(`subharmonic`), and the rub indicator's ``fractional``, ``reverse`` and ``nonsync`` signatures (`rub`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..signal.spectrum import full_spectrum
from .spectra import Line, find_lines, orbit_xy
from .subharmonic import Fractional, fractional_lines, whirl_candidate

__all__ = ["SpectrumWindow", "window_spectrum"]


@dataclass(frozen=True)
class SpectrumWindow:
    """What one spectrum window of a plane shows.

    Attributes
    ----------
    lines : tuple of Line
        The non-harmonic lines, strongest first.
    fractional : tuple of Fractional
        The fractional lines (n/m X below 1X) that are not whirl candidates, strongest first.
    whirl : Line or None
        The whirl candidate (`subharmonic.whirl_candidate`).
    fractional_amp : float
        Amplitude of the strongest of ``fractional`` (m), 0 if none.
    reverse_amp : float
        Σ over the reverse lines that are not fractional of their excess over the forward content at the same
        order (m): an elliptical forward whirl has a smaller reverse image, a friction-driven backward whirl
        does not.
    line_power : float
        Σ A² of the low-order (< 2X) lines (m²): what the whirl and the subharmonics, reported on their own,
        take from the synchronous fit's residual.
    """

    lines: tuple[Line, ...]
    fractional: tuple[Fractional, ...]
    whirl: Line | None
    fractional_amp: float
    reverse_amp: float
    line_power: float


def _amp_at(orders: np.ndarray, amp: np.ndarray, order: float) -> float:
    """Largest bin within one bin of ``order`` in a spectrum."""
    step = orders[1] - orders[0]
    k = int(np.clip(np.searchsorted(orders, order), 1, len(orders) - 2))
    return float(amp[k - 1:k + 2].max()) if abs(orders[k] - order) <= 2 * step else 0.0


def window_spectrum(grids: Sequence[np.ndarray], angle_x_deg: float, angle_y_deg: float, *,
                    points_per_rev: int, line_min_amplitude: float, line_min_rel_1x: float,
                    fraction_tol: float) -> SpectrumWindow:
    """The spectrum window over consecutive revolutions of a plane.

    Parameters
    ----------
    grids : sequence of numpy.ndarray
        Per revolution, oldest first, shape (2, points_per_rev + 1): the X and Y readings (m) at phases
        2π j / points_per_rev, j = 0 .. points_per_rev (the last column is the next revolution's first).
    angle_x_deg, angle_y_deg : float
        The probes' mounting angles (deg from +x towards +y).
    points_per_rev : int
    line_min_amplitude : float
        Smallest line that counts (m).
    line_min_rel_1x : float
        Smallest line relative to the forward 1X line.
    fraction_tol : float
        A line within this of n/m X is fractional (orders).
    """
    n = points_per_rev
    g = np.concatenate([gr[:, :n] for gr in grids] + [grids[-1][:, n:]], axis=1)
    ox, oy = orbit_xy(g[0], g[1], angle_x_deg, angle_y_deg)
    phase = 2 * np.pi * np.arange(g.shape[1]) / n
    orders, amp = full_spectrum(ox, oy, phase, n)
    one_x = float(amp[np.argmin(np.abs(orders - 1.0))])
    floor = max(line_min_amplitude, line_min_rel_1x * one_x)
    lines = tuple(find_lines(orders, amp, min_amplitude=floor, min_rel=0.0))
    every_fractional = fractional_lines(lines, tol=fraction_tol)
    # A forward line in the whirl band and not locked at ½X is a whirl candidate, not a subharmonic.
    fractional = tuple(f for f in every_fractional if whirl_candidate([f.line]) is None)
    # A fractional line is the "fractional" signature already: not counted a second time as reverse.
    frac = [f.line for f in every_fractional]
    reverse = sum(max(0.0, ln.amplitude - _amp_at(orders, amp, ln.order))
                  for ln in lines if ln.direction == "reverse" and not any(ln is f for f in frac))
    return SpectrumWindow(lines=lines, fractional=fractional, whirl=whirl_candidate(lines),
                          fractional_amp=max((f.line.amplitude for f in fractional), default=0.0),
                          reverse_amp=reverse,
                          line_power=sum(ln.amplitude ** 2 for ln in lines if ln.order < 2.0))
