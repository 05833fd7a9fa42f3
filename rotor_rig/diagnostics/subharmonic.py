"""Fractional (sub- and inter-harmonic) lines n/m X and oil whirl, from full spectra of a probe pair.

* A line within ``tol`` of n/m X (m = 2..5, not an integer order) is a fractional line: ½X, ⅓X, ⅔X, ¼X, ⅕X,
  ... as rub or looseness produce (Muszynska, *Rotordynamics*, 2005; Bently & Hatch, 2002).
* Oil whirl (Bently & Hatch, *Fundamentals of Rotating Machinery Diagnostics*, 2002): a FORWARD line at
  0.38–0.49X whose order stays constant while the speed changes, over successive windows. A line locked at
  exactly 0.5X is a subharmonic, not whirl.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from .spectra import Line

__all__ = ["FRACTIONS", "Fractional", "WhirlTracker", "fractional_lines", "whirl_candidate"]

FRACTIONS = tuple(sorted({Fraction(n, m) for m in range(2, 6) for n in range(1, 5 * m) if n % m}))
"""Orders n/m with m = 2..5 below 5X, excluding integers."""


@dataclass(frozen=True)
class Fractional:
    """A line found near a fraction n/m of the running speed.

    Attributes
    ----------
    fraction : fractions.Fraction
        The nearest n/m.
    line : Line
        The line itself (its interpolated order, amplitude and direction).
    """

    fraction: Fraction
    line: Line


def fractional_lines(lines: Sequence[Line], *, tol: float = 0.01, max_order: float = 1.0
                     ) -> list[Fractional]:
    """The lines within ``tol`` orders of some n/m (m <= 5) below ``max_order``; strongest first.

    The default keeps the subharmonics (below 1X), the rub and looseness family; above 1X a free
    vibration at a natural frequency too often falls within ``tol`` of some n/m.

    >>> lines = [Line(0.497, 1e-6, "forward"), Line(0.43, 1e-6, "forward")]
    >>> [str(f.fraction) for f in fractional_lines(lines)]
    ['1/2']
    """
    out = []
    for ln in lines:
        if ln.order >= max_order:
            continue
        frac = min(FRACTIONS, key=lambda f: abs(float(f) - ln.order))
        if abs(float(frac) - ln.order) < tol:
            out.append(Fractional(frac, ln))
    return out


def whirl_candidate(lines: Sequence[Line], band: tuple[float, float] = (0.38, 0.49), lock_tol: float = 0.005
                    ) -> Line | None:
    """The strongest forward line in the whirl band and not locked at 0.5X, or None."""
    for ln in lines:
        if ln.direction == "forward" and band[0] <= ln.order <= band[1] and abs(ln.order - 0.5) > lock_tol:
            return ln
    return None


class WhirlTracker:
    """Oil whirl: a whirl candidate whose order stays within ``order_tol`` over ``n_windows`` windows.

    Parameters
    ----------
    n_windows : int
        Successive spectrum windows the candidate must persist in.
    order_tol : float
        Largest spread (max − min) of its order over those windows.
    """

    def __init__(self, n_windows: int = 3, order_tol: float = 0.01) -> None:
        self.n_windows = int(n_windows)
        self.order_tol = float(order_tol)
        self._orders: list[float | None] = []

    def update(self, candidate: Line | None) -> float | None:
        """Add one window's candidate; return the whirl order when the test passes, else None."""
        self._orders.append(None if candidate is None else candidate.order)
        self._orders = self._orders[-self.n_windows:]
        if len(self._orders) < self.n_windows or any(o is None for o in self._orders):
            return None
        o = np.asarray(self._orders, dtype=float)
        return float(o.mean()) if np.ptp(o) <= self.order_tol else None
