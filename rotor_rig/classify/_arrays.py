"""Input checks shared by the classifier tests: one message style for short, non-finite or mis-shaped data."""

from __future__ import annotations

import numpy as np


def as_points(points: np.ndarray, name: str, min_n: int, why: str) -> np.ndarray:
    """``points`` as a finite float array of shape (N, d); a 1-D series becomes (N, 1).

    Raises
    ------
    ValueError
        If the array is not 1-D or 2-D, has fewer than ``min_n`` rows (``why`` says what needs them), or holds
        NaN or infinity.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim == 1:
        p = p[:, None]
    if p.ndim != 2 or p.shape[1] < 1:
        raise ValueError(f"{name} must have shape (N,) or (N, d), got {np.shape(points)}")
    if p.shape[0] < min_n:
        raise ValueError(f"{name} has {p.shape[0]} points; {why} needs at least {min_n}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name} contains NaN or infinity (a diverged run?); classify only finite data")
    return p


def as_series(series: np.ndarray, name: str, min_n: int, why: str) -> np.ndarray:
    """``series`` as a finite 1-D float array of at least ``min_n`` samples (errors as :func:`as_points`)."""
    s = np.asarray(series, dtype=float)
    if s.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {s.shape}")
    return as_points(s, name, min_n, why)[:, 0]
