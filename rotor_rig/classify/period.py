"""Period-n test on a Poincaré section and single-linkage cluster count (MODEL.md §12.5, step 1).

A response that repeats every n revolutions returns to the same n section points, so the sequence P_k is
n-periodic: ‖P_{k+n} − P_k‖ stays below a tolerance for every k. The tolerance is relative to the orbit
size A, so the test reads the same in metres or in dimensionless units; a floor on A keeps a period-1
orbit (whose section spread is numerical noise, A → 0) from being judged against its own noise.

Examples
--------
>>> p = np.array([[1.0, 0.0], [-1.0, 0.0]] * 20)
>>> period_n(p), cluster_count(p, 1e-3)
(2, 2)
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ._arrays import as_points

__all__ = ["cluster_count", "orbit_size", "period_n"]


def orbit_size(points: np.ndarray, size_floor: float = 1e-7) -> float:
    """Orbit size A = max(peak-to-peak over the coordinates, ``size_floor``) (MODEL.md §12.5).

    Parameters
    ----------
    points : numpy.ndarray
        Section points, shape (N, d) or (N,), unit of the coordinates (m on the rig).
    size_floor : float
        Lower bound on A in the same unit; 1e-7 m on the rig, about 1e-3 of the smallest orbit of interest.

    Returns
    -------
    float
        A, in the unit of ``points``.
    """
    p = as_points(points, "points", 1, "the orbit size")
    if not size_floor > 0.0:
        raise ValueError(f"size_floor must be > 0, got {size_floor!r}")
    return float(max(np.max(np.ptp(p, axis=0)), size_floor))


def _components(p: np.ndarray, tol: float) -> tuple[int, np.ndarray]:
    """Single-linkage components of the points at distance < ``tol``: (count, label per point)."""
    # Single linkage at tol is exactly the connected components of the graph "closer than tol"; a k-d tree
    # finds those pairs in O(N log N), where a full linkage tree would need all N² distances.
    r = float(np.nextafter(tol, 0.0))  # query_pairs includes distance == r; the test is strict
    pairs = cKDTree(p).query_pairs(r, output_type="ndarray")
    n = len(p)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    count, labels = connected_components(graph, directed=False)
    return int(count), labels


def cluster_count(points: np.ndarray, tol: float) -> int:
    """Number of clusters of the points under single linkage at distance ``tol``.

    Two points belong to the same cluster when a chain of points joins them with every link shorter than
    ``tol`` (Euclidean). A converged period-n orbit gives n clusters at the period tolerance.

    Parameters
    ----------
    points : numpy.ndarray
        Points, shape (N, d) or (N,).
    tol : float
        Linkage distance, > 0, in the unit of ``points``.

    Returns
    -------
    int
        Number of clusters, 1 .. N.

    Raises
    ------
    ValueError
        If ``points`` is empty, mis-shaped or not finite, or ``tol`` is not a positive number.
    """
    p = as_points(points, "points", 1, "cluster_count")
    if not (np.isfinite(tol) and tol > 0.0):
        raise ValueError(f"tol must be a finite number > 0, got {tol!r}")
    return _components(p, tol)[0]


def period_n(points: np.ndarray, tol_rel: float = 1e-3, n_max: int = 16, *,
             size_floor: float = 1e-7, orbit_extent: float | None = None) -> int | None:
    """Smallest period n of a sequence of Poincaré points, or None when it is not periodic up to ``n_max``.

    n is accepted when max_k ‖P_{k+n} − P_k‖ < tol_P over all k = 1 .. N − n, with tol_P = ``tol_rel``·A and
    A the :func:`orbit_size`, and when the points form exactly n clusters under single linkage at tol_P
    (MODEL.md §12.5). The cross-check rejects an orbit whose n points the tolerance cannot tell apart: such a
    sequence is returned as not periodic (None) rather than with a wrong n.

    Parameters
    ----------
    points : numpy.ndarray
        Section points in time order, shape (N, d) (e.g. Disk-2 (x, y) [m]) or (N,) for a scalar series.
        Use steady-state points only: the test checks every k, so a transient left in the record fails it.
    tol_rel : float
        Tolerance relative to A. 1e-3 suits integration at rtol ≤ 1e-8 (or RK4 with h ≤ 4 µs on the rig).
    n_max : int
        Largest period tried.
    size_floor : float
        Floor on A in the unit of ``points`` (1e-7 m on the rig; pick the scale of the orbit itself for
        dimensionless data, where a period-1 orbit has A = 0).
    orbit_extent : float, optional
        Peak-to-peak size of the whole orbit (not just its section points), in the unit of ``points``. MODEL
        §12.5's A is the orbit size: without it A comes from the section points, which for a period-1 orbit
        collapse to the floor and make the tolerance tighter than any integrator's repeatability.

    Returns
    -------
    int or None
        The period, 1 .. ``n_max``; None if no n passes both tests.

    Raises
    ------
    ValueError
        If there are fewer than 2·``n_max`` points (each phase of the longest cycle must recur at least
        once), the points are not finite, or a parameter is out of range.
    """
    if int(n_max) != n_max or n_max < 1:
        raise ValueError(f"n_max must be an integer >= 1, got {n_max!r}")
    if not (np.isfinite(tol_rel) and tol_rel > 0.0):
        raise ValueError(f"tol_rel must be a finite number > 0, got {tol_rel!r}")
    n_max = int(n_max)
    p = as_points(points, "points", 2 * n_max, f"the period test up to n_max = {n_max}")
    size = orbit_size(p, size_floor)
    if orbit_extent is not None:
        if not (np.isfinite(orbit_extent) and orbit_extent >= 0.0):
            raise ValueError(f"orbit_extent must be a finite number >= 0, got {orbit_extent!r}")
        size = max(size, float(orbit_extent))
    tol = tol_rel * size
    for n in range(1, n_max + 1):
        if np.max(np.linalg.norm(p[n:] - p[:-n], axis=1)) < tol:
            # Once the shift test passes, each phase class is chained within tol, so there are at most n
            # clusters; the count does not depend on n, so no larger n could match it: the first n decides.
            return n if _components(p, tol)[0] == n else None
    return None
