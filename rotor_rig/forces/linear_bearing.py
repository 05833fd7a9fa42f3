"""Isotropic linear spring-damper support, for rigid-support and linearised studies (MODEL.md §15.3)."""

from __future__ import annotations

import numba

__all__ = ["linear_bearing_force"]


@numba.njit(cache=True)
def linear_bearing_force(
    x: float, y: float, vx: float, vy: float, stiffness: float, damping: float
) -> tuple[float, float]:
    """Force of an isotropic linear spring-damper on the journal, F = −k X − c Ẋ.

    Parameters
    ----------
    x, y : float
        Journal centre displacement relative to the support centre (m).
    vx, vy : float
        Journal centre velocity (m/s).
    stiffness : float
        Support stiffness k (N/m), the same in x and y.
    damping : float
        Support damping c (N s/m), the same in x and y.

    Returns
    -------
    fx, fy : float
        Force on the journal (N).
    """
    return -stiffness * x - damping * vx, -stiffness * y - damping * vy
