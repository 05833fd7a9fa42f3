"""Shape of a Poincaré section: correlation dimension and closed rings (MODEL.md §12.5 step 2b).

A quasi-periodic response (a 2-torus, or m tori for a modulated period-m orbit) cuts the section in m
closed curves, so the points are one-dimensional (D2 ≈ 1) and, ordered by angle around each ring's
centroid, step from neighbour to neighbour. A chaotic response fills a set of fractal dimension above 1,
often a scattered cloud (D2 > 1.3). A periodic one gives a finite set of points (D2 ≈ 0).

References
----------
P. Grassberger, I. Procaccia, "Characterization of strange attractors", Phys. Rev. Lett. 50 (1983) 346–349;
"Measuring the strangeness of strange attractors", Physica D 9 (1983) 189–208.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.distance import pdist

from ._arrays import as_points
from .period import _components

__all__ = ["MIN_POINTS", "correlation_dimension", "poincare_geometry"]

MIN_POINTS = 50
"""Fewest points for a dimension estimate (a scaling range needs a few hundred pairs per decade)."""

D2_POINTS_MAX = 0.5
D2_SCATTERED_MIN = 1.3


def _normalised(points: np.ndarray) -> np.ndarray:
    """Coordinates centred and divided by their standard deviation; constant coordinates dropped."""
    # x and y of an orbit can differ in size (an elliptical orbit) and a 4-D section mixes metres with
    # metres per second; unit variance per coordinate weighs them alike.
    p = points - points.mean(axis=0)
    sd = p.std(axis=0)
    keep = sd > 1e-12 * max(float(sd.max()), np.finfo(float).tiny)
    return p[:, keep] / sd[keep]


def _subsample(p: np.ndarray, max_points: int) -> np.ndarray:
    # Evenly spaced in time, so the subsample covers the whole record; deterministic, unlike a random draw.
    if len(p) <= max_points:
        return p
    return p[np.linspace(0, len(p) - 1, max_points).round().astype(int)]


def correlation_dimension(points: np.ndarray, *, c_range: tuple[float | None, float] = (None, 0.2),
                          n_r: int = 12, max_points: int = 2000) -> float:
    """Correlation dimension D2 of a point set (Grassberger & Procaccia 1983).

    C(r) is the fraction of point pairs closer than r, and D2 is the slope of log C against log r in the
    scaling range, fitted by least squares at ``n_r`` levels of C spaced evenly in log C.

    Parameters
    ----------
    points : numpy.ndarray
        Section points, shape (N, d) or (N,), any units (each coordinate is scaled to unit variance).
    c_range : (float or None, float)
        The scaling range, as fractions of pairs (C_low, C_high). The range is set by C rather than by r
        so that it adapts to the attractor's size and to N. C_high = 0.2 stays below the scale where C
        saturates at the attractor's size (for a circle the local slope at C = 0.2 is still 1.03, for a
        uniform square 1.74 against 2). C_low = None means max(1e-3, 20/N): about 20 neighbours per point,
        which averages over the gaps of a finite sample (evenly spaced points on a curve give a staircase
        C(r) below a few spacings) and keeps about 10N pairs in the smallest ball; below N = 400 it stops
        at C_high / 4, so that the range spans a factor 4 in C however few the points.
    n_r : int
        Number of levels in the fit, >= 3.
    max_points : int
        Larger sets are thinned evenly in time to this many points (the N² pair distances dominate the
        cost; 2000 points give 2·10⁶ pairs).

    Returns
    -------
    float
        D2 >= 0. About 0 for a finite set of points, 1 for curves, 2 for an area-filling cloud; the Hénon
        attractor gives 1.21 in Grassberger & Procaccia (1983). A set with fewer distinct distances than
        the range needs (e.g. a few repeated points) returns 0.

    Raises
    ------
    ValueError
        If there are fewer than :data:`MIN_POINTS` points, they are not finite, or the range is invalid.
    """
    p = as_points(points, "points", MIN_POINTS, "a correlation dimension")
    c_low, c_high = c_range
    n = min(len(p), int(max_points))
    c_low = max(1e-3, min(20.0 / n, c_high / 4)) if c_low is None else float(c_low)
    if not 0.0 < c_low < c_high <= 1.0:
        raise ValueError(f"c_range must satisfy 0 < C_low < C_high <= 1, got ({c_low!r}, {c_high!r})")
    if int(n_r) != n_r or n_r < 3:
        raise ValueError(f"n_r must be an integer >= 3, got {n_r!r}")
    if max_points < MIN_POINTS:
        raise ValueError(f"max_points must be >= {MIN_POINTS}, got {max_points!r}")
    x = _normalised(_subsample(p, int(max_points)))
    if x.shape[1] == 0:
        return 0.0  # all points coincide
    d = np.sort(pdist(x))
    levels = np.geomspace(c_low, c_high, int(n_r))
    # r at which C(r) = level: the distance of that rank among the sorted pair distances.
    r = d[np.clip(np.ceil(levels * len(d)).astype(int) - 1, 0, len(d) - 1)]
    if r[0] <= 0.0 or r[-1] <= r[0]:
        return 0.0  # the smallest ball holds coincident points only: a finite set, dimension 0
    slope = np.polyfit(np.log(r), np.log(levels), 1)[0]
    return float(max(slope, 0.0))


def _angle_order_ratio(x: np.ndarray) -> float:
    """Mean step between points in angle order about their centroid / mean nearest-neighbour distance."""
    c = x - x.mean(axis=0)
    order = np.argsort(np.arctan2(c[:, 1], c[:, 0]), kind="stable")
    ring = x[order]
    steps = np.linalg.norm(np.diff(ring, axis=0, append=ring[:1]), axis=1)
    nn = cKDTree(x).query(x, k=2)[0][:, 1]
    mean_nn = float(nn.mean())
    return float(steps.mean() / mean_nn) if mean_nn > 0 else np.inf


def poincare_geometry(points: np.ndarray, *, ring_link: float = 3.0, closed_ratio_max: float = 2.0,
                      min_ring: int = 10) -> dict[str, Any]:
    """Closed rings or scattered points: the geometric test of MODEL.md §12.5 step 2b.

    1. Coordinates are scaled to unit variance and D2 is estimated (:func:`correlation_dimension`).
    2. Rings: single-linkage clusters at ``ring_link`` times the 95th percentile of the nearest-neighbour
       distance. Points on one curve are chained by their neighbours along it, so each curve is one
       cluster, while curves farther apart than that are counted separately.
    3. Closed-curve indicator: in each ring of at least ``min_ring`` points, the points are ordered by
       angle around the ring's centroid and the mean step along that order is divided by the mean
       nearest-neighbour distance. On a closed curve around its centroid the order follows the curve and
       the ratio is about 1 (measured 1.2 on a circle, 1.6 on elongated rings); in a cloud consecutive
       angles jump across it and the ratio grows like √N (measured 5–8 for 200–500 points). ``ratio`` is
       the largest over the rings.

    Parameters
    ----------
    points : numpy.ndarray
        Section points, shape (N, 2) (or (N, d), d >= 2: the first two normalised coordinates give the
        angle), at least :data:`MIN_POINTS`.
    ring_link : float
        Linkage distance in nearest-neighbour units.
    closed_ratio_max : float
        Largest ``ratio`` of a closed curve.
    min_ring : int
        Smaller clusters are stray points, not rings; they neither count as rings nor enter ``ratio``.

    Returns
    -------
    dict
        ``D2`` (float); ``rings`` (int, clusters of at least ``min_ring`` points); ``ratio`` (float, inf if
        there is no ring); ``closed`` (bool, every ring passes ``closed_ratio_max``); ``verdict``: "points"
        if D2 < 0.5, "scattered" if D2 > 1.3, otherwise "curve" (the set is one-dimensional; ``closed``
        says whether it is closed rings, the quasi-periodic signature, or an open curve such as the
        graph of a one-dimensional map).

    Raises
    ------
    ValueError
        If there are fewer than :data:`MIN_POINTS` points, fewer than two coordinates, or non-finite values.
    """
    p = as_points(points, "points", MIN_POINTS, "the section geometry")
    if p.shape[1] < 2:
        raise ValueError(f"poincare_geometry needs points with at least 2 coordinates, got shape {p.shape}")
    d2 = correlation_dimension(p)
    x = _normalised(p)
    if x.shape[1] < 2:
        # A segment or a point: no angle to order by, hence no closed curve.
        rings, ratio = (1, np.inf)
    else:
        x = x[:, :2]
        nn = cKDTree(x).query(x, k=2)[0][:, 1]
        link = ring_link * float(np.quantile(nn, 0.95))
        if link > 0:
            _, labels = _components(x, link)
            sizes = np.bincount(labels)
            big = np.flatnonzero(sizes >= min_ring)
        else:
            big = np.array([], dtype=int)  # all points coincide
        rings = len(big)
        ratios = [_angle_order_ratio(x[labels == k]) for k in big]
        ratio = max(ratios) if ratios else np.inf
    verdict = "points" if d2 < D2_POINTS_MAX else "scattered" if d2 > D2_SCATTERED_MIN else "curve"
    return {"D2": d2, "rings": int(rings), "ratio": float(ratio), "closed": bool(ratio <= closed_ratio_max),
            "verdict": verdict}
