"""Order and full (forward / reverse) spectra of an X/Y probe pair over whole revolutions, and a line finder.

The spectra themselves are `rotor_rig.signal.spectrum` (phase resampling, Hann window, interpolated peaks);
this module turns a probe pair into the orbit x + i y and picks out the lines that are not harmonics of the
running speed.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np

from ..signal.spectrum import dominant_lines, full_spectrum
from .order_tracking import centerline

__all__ = ["Line", "find_lines", "orbit_xy", "pair_full_spectrum", "pair_to_xy"]

Direction = Literal["forward", "reverse"]


@dataclass(frozen=True)
class Line:
    """A spectral line of the full spectrum.

    Attributes
    ----------
    order : float
        |f| / f_rot, interpolated between bins (> 0).
    amplitude : float
        Radius of the whirl component (unit of the signal), window gain corrected.
    direction : {"forward", "reverse"}
        Forward whirls with the rotation (+x towards +y), reverse against it.
    """

    order: float
    amplitude: float
    direction: Direction


def orbit_xy(d_x: np.ndarray, d_y: np.ndarray, angle_x_deg: float, angle_y_deg: float
             ) -> tuple[np.ndarray, np.ndarray]:
    """Shaft x, y (m) from the readings of an X/Y probe pair (any shape), by `centerline`'s 2×2 solve."""
    (xx, xy), (yx, yy) = _pair_inverse(float(angle_x_deg), float(angle_y_deg))
    return xx * d_x + xy * d_y, yx * d_x + yy * d_y


def pair_to_xy(angle_x_deg: float, angle_y_deg: float) -> np.ndarray:
    """The 2×2 matrix of `orbit_xy`: shaft (x, y) = ``pair_to_xy(a_x, a_y) @ (d_x, d_y)``; ValueError for
    parallel probes.

    >>> np.round(pair_to_xy(0.0, 90.0), 12) + 0.0
    array([[1., 0.],
           [0., 1.]])
    """
    return np.array(_pair_inverse(float(angle_x_deg), float(angle_y_deg)))


@lru_cache(maxsize=64)
def _pair_inverse(angle_x_deg: float, angle_y_deg: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """Rows of the 2×2 inverse that maps (d_x, d_y) to (x, y)."""
    ex = centerline(1.0, 0.0, angle_x_deg, angle_y_deg)
    ey = centerline(0.0, 1.0, angle_x_deg, angle_y_deg)
    return (ex[0], ey[0]), (ex[1], ey[1])


def pair_full_spectrum(d_x: np.ndarray, d_y: np.ndarray, angle_x_deg: float, angle_y_deg: float,
                       phase_rad: np.ndarray, points_per_rev: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """Full spectrum of the orbit measured by an X/Y pair: positive orders forward, negative reverse.

    Parameters
    ----------
    d_x, d_y : numpy.ndarray
        Readings of the X and Y probes (m), shape (N,).
    angle_x_deg, angle_y_deg : float
        Their mounting angles (deg from +x towards +y).
    phase_rad : numpy.ndarray
        Shaft phase at the samples (rad), non-decreasing, spanning whole revolutions.
    points_per_rev : int
        Phase-grid points per revolution.
    """
    x, y = orbit_xy(d_x, d_y, angle_x_deg, angle_y_deg)
    return full_spectrum(x, y, phase_rad, points_per_rev)


def find_lines(orders: np.ndarray, amp: np.ndarray, *, min_amplitude: float = 0.0, min_rel: float = 0.01,
               harmonic_tol: float = 0.02, n: int = 40) -> list[Line]:
    """Lines of a full spectrum other than DC and the running-speed harmonics 1X, 2X, 3X, ... (either way).

    Parameters
    ----------
    orders, amp : numpy.ndarray
        A full spectrum (`pair_full_spectrum`), orders increasing and evenly spaced.
    min_amplitude : float
        Lines below this amplitude (unit of the signal) are dropped.
    min_rel : float
        Lines below this fraction of the strongest line are dropped.
    harmonic_tol : float
        A line within this many orders of an integer is a harmonic and not returned.
    n : int
        At most this many lines (before the harmonics are removed).

    Returns
    -------
    list of Line
        Strongest first.
    """
    a_all = np.asarray(amp, dtype=float)
    top = float(np.max(np.where(np.isclose(np.asarray(orders, dtype=float), 0.0), 0.0, a_all), initial=0.0))
    if top <= 0.0:
        return []
    # An absolute floor becomes a relative one, so the noise's local maxima are not interpolated at all.
    rel = max(min_rel, min_amplitude / top)
    out = []
    for o, a in dominant_lines(orders, amp, n=n, min_rel=rel):
        if a < min_amplitude or abs(o - round(o)) < harmonic_tol:
            continue
        out.append(Line(abs(o), a, "forward" if o > 0 else "reverse"))
    return out
