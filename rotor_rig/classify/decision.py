"""The motion classifier of MODEL.md §12.5: period-n, quasi-periodic or chaotic, and the rub flag.

Decision, in MODEL.md's order:

1. periodic ("period-n") if the period test passes on the Poincaré points (:func:`period_n`);
2. otherwise "chaotic" if at least two of the three tests vote chaos:
   a. 0–1 test, K > 0.8 (:func:`zero_one_test`, on ``series`` or else on the section's x);
   b. section geometry "scattered", D2 > 1.3 (:func:`poincare_geometry`);
   c. largest Lyapunov exponent λ1 > 0.01 per iteration (per revolution), when supplied;
3. otherwise "quasi-periodic".

A test without data (no λ1 given, a series shorter than the 0–1 test needs) does not vote, so chaos then
needs both remaining votes. The broadband floor of the spectrum (MODEL.md step 2d) is reported, and its
vote recorded, but it is not counted: the decision rule counts a–c only.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from types import MappingProxyType
from typing import Any

import numpy as np

from ..signal.spectrum import dominant_lines
from ._arrays import as_points, as_series
from .geometry import MIN_POINTS, poincare_geometry
from .period import period_n
from .spectrum_floor import broadband_floor_db
from .zero_one import MIN_SERIES, zero_one_test

__all__ = ["CHAOS_VOTES_NEEDED", "K_CHAOS", "LAMBDA_CHAOS", "SPECTRUM_CHAOS_DB", "Classification", "classify"]

K_CHAOS = 0.8
"""0–1 test: K above this votes chaos (Gottwald & Melbourne 2009; MODEL.md §12.5 2a)."""
LAMBDA_CHAOS = 0.01
"""λ1 per iteration (per revolution) above this votes chaos (MODEL.md §12.5 2c)."""
SPECTRUM_CHAOS_DB = 20.0
"""Broadband floor this far above the reference noise floor reads as chaos (MODEL.md §12.5 2d; advisory)."""
CHAOS_VOTES_NEEDED = 2
LOCAL_RUB_MAX = 0.5
FULL_RUB_MIN = 0.95


@dataclass(frozen=True)
class Classification:
    """Result of :func:`classify`.

    Attributes
    ----------
    motion : str
        "period-1" .. "period-16" (up to ``n_max``), "quasi-periodic" or "chaotic".
    period : int or None
        n for a periodic motion, else None.
    K : float or None
        0–1 test result; None when periodic or when the series is shorter than the test needs.
    D2 : float or None
        Correlation dimension of the section; None when periodic or with too few points.
    geometry : Mapping or None
        The :func:`poincare_geometry` result (D2, rings, ratio, closed, verdict), read-only.
    lyapunov : float or None
        λ1 per iteration, as supplied.
    spectrum_floor_db : float or None
        Broadband floor above the reference noise floor [dB], when a spectrum was supplied.
    votes : Mapping[str, bool or None]
        Chaos votes of "zero_one", "geometry", "lyapunov" (counted) and "spectrum" (advisory); None means
        the test was not run. All None for a periodic motion, which needs no vote.
    rub : bool or None
        Max Disk-2 radius above the clearance δ (or, without them, any time in contact); None if unknown.
    rub_kind : str or None
        "none", "local" (contact fraction < 0.5), "partial", or "full annular" (>= 0.95); None if unknown.
    contact_fraction : float or None
        Fraction of the steady window in stator contact, as supplied.
    """

    motion: str
    period: int | None
    K: float | None
    D2: float | None
    geometry: Mapping[str, Any] | None
    lyapunov: float | None
    spectrum_floor_db: float | None
    votes: Mapping[str, bool | None]
    rub: bool | None
    rub_kind: str | None
    contact_fraction: float | None

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict: mappings become dicts, and infinite or NaN floats become None."""
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}


def _plain(v: Any) -> Any:
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, bool | np.bool_):
        return bool(v)
    if isinstance(v, int | np.integer):
        return int(v)
    if isinstance(v, float | np.floating):
        return float(v) if math.isfinite(v) else None  # strict JSON has no inf or NaN
    return v


def _optional_float(name: str, v: float | None, lo: float = -math.inf, hi: float = math.inf) -> float | None:
    if v is None:
        return None
    v = float(v)
    if not (math.isfinite(v) and lo <= v <= hi):
        raise ValueError(f"{name} must be a finite number in [{lo}, {hi}], got {v!r}")
    return v


def _rub(max_radius: float | None, clearance: float | None, contact_fraction: float | None
         ) -> tuple[bool | None, str | None]:
    if (max_radius is None) != (clearance is None):
        raise ValueError("max_radius and clearance go together: pass both or neither")
    if max_radius is not None:
        rub = max_radius > clearance
    elif contact_fraction is not None:
        rub = contact_fraction > 0.0
    else:
        return None, None
    if not rub:
        return False, "none"
    if contact_fraction is None:
        return True, None
    # A rub seen in the radius but not in sampled contact (a touch shorter than a sample) is local.
    if contact_fraction < LOCAL_RUB_MAX:
        return True, "local"
    return True, "full annular" if contact_fraction >= FULL_RUB_MIN else "partial"


def classify(poincare_xy: np.ndarray, *, series: np.ndarray | None = None,
             spectrum: tuple[np.ndarray, ...] | None = None, lyapunov: float | None = None,
             contact_fraction: float | None = None, max_radius: float | None = None,
             clearance: float | None = None, tol_rel: float = 1e-3, n_max: int = 16,
             size_floor: float = 1e-7, orbit_extent: float | None = None, seed: int = 0) -> Classification:
    """Classify a steady response from its Poincaré section and optional extra evidence (MODEL.md §12.5).

    Parameters
    ----------
    poincare_xy : numpy.ndarray
        Section points in time order, shape (N, 2): Disk-2 (x, y) once per revolution [m] (or (N, d), e.g.
        the normalised 4-D section), N >= 2·``n_max``; 200–500 points for the chaos tests.
    series : numpy.ndarray, optional
        Scalar series for the 0–1 test, one value per revolution. Default: the section's first coordinate.
    spectrum : tuple, optional
        (orders, amplitude) from ``rotor_rig.signal.order_spectrum`` or ``full_spectrum``, or (orders,
        amplitude, lines) with lines as from ``dominant_lines``. Without lines, the ten strongest above 1e-3
        of the largest are taken.
    lyapunov : float, optional
        λ1 per iteration (per revolution), e.g. from :func:`largest_lyapunov` on a revolution map.
    contact_fraction : float, optional
        Fraction of the steady window with the disk in stator contact, in [0, 1].
    max_radius, clearance : float, optional
        Largest Disk-2 radius over the steady window and the radial clearance δ [m]; both or neither.
    tol_rel, n_max, size_floor, orbit_extent : float, int, float, float
        Period test settings (:func:`period_n`), lengths in the unit of ``poincare_xy``; ``orbit_extent`` is
        the peak-to-peak size of the whole orbit (MODEL.md §12.5's A), recommended whenever known.
    seed : int
        Seed of the 0–1 test's random frequencies.

    Returns
    -------
    Classification

    Raises
    ------
    ValueError
        If the section has too few points for the period test or non-finite values, or an optional input is
        out of range.
    """
    p = as_points(poincare_xy, "poincare_xy", 2 * int(n_max), f"the period test up to n_max = {n_max}")
    lyapunov = _optional_float("lyapunov", lyapunov)
    contact_fraction = _optional_float("contact_fraction", contact_fraction, 0.0, 1.0)
    max_radius = _optional_float("max_radius", max_radius, 0.0)
    clearance = _optional_float("clearance", clearance, 0.0)
    rub, rub_kind = _rub(max_radius, clearance, contact_fraction)
    s = p[:, 0] if series is None else as_series(series, "series", 1, "the 0–1 test")

    n = period_n(p, tol_rel, n_max, size_floor=size_floor, orbit_extent=orbit_extent)
    if n is not None:
        no_votes = MappingProxyType(dict.fromkeys(("zero_one", "geometry", "lyapunov", "spectrum")))
        return Classification(f"period-{n}", n, None, None, None, lyapunov, None, no_votes, rub, rub_kind,
                              contact_fraction)

    k = zero_one_test(s, seed=seed) if len(s) >= MIN_SERIES else None
    geometry = poincare_geometry(p) if len(p) >= MIN_POINTS and p.shape[1] >= 2 else None
    floor_db = None
    if spectrum is not None:
        orders, amp = spectrum[0], spectrum[1]
        lines = spectrum[2] if len(spectrum) > 2 else dominant_lines(orders, amp, n=10, min_rel=1e-3)
        floor_db = broadband_floor_db(orders, amp, lines)
    votes = {
        "zero_one": None if k is None else bool(k > K_CHAOS),
        "geometry": None if geometry is None else geometry["verdict"] == "scattered",
        "lyapunov": None if lyapunov is None else bool(lyapunov > LAMBDA_CHAOS),
        "spectrum": None if floor_db is None else bool(floor_db > SPECTRUM_CHAOS_DB),
    }
    n_chaos = sum(bool(votes[t]) for t in ("zero_one", "geometry", "lyapunov"))
    motion = "chaotic" if n_chaos >= CHAOS_VOTES_NEEDED else "quasi-periodic"
    return Classification(motion, None, k, None if geometry is None else geometry["D2"],
                          None if geometry is None else MappingProxyType(dict(geometry)), lyapunov, floor_db,
                          MappingProxyType(votes), rub, rub_kind, contact_fraction)
