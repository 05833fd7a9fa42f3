"""Rub-impact of a disk rim on a rigid stator ring (MODEL.md §8.1–8.3).

Normal force: Hertz law of exponent 1.5 with Hunt–Crossley dissipation on the radial (penetration) velocity.
Tangential force: Coulomb friction with a regularised sign, opposing the sliding of the rim on the stator,
and its torque about the spin axis.

References
----------
Hunt, K. H., Crossley, F. R. E. (1975). Coefficient of restitution interpreted as damping in vibroimpact.
J. Appl. Mech. 42(2), 440-445.
Nan, Zhou, Wang, Qiu, Wang (2025). Rubbing dynamics of dual-disk rotor system supported by oil film bearing.
Shock and Vibration 2025:5596094, eqs. 32-35 (reconstructed in MODEL.md §8).
"""

from __future__ import annotations

import math

import numba

__all__ = ["rub_force"]


@numba.njit(cache=True)
def rub_force(
    x: float,
    y: float,
    vx: float,
    vy: float,
    omega: float,
    clearance: float,
    stiffness: float,
    friction: float,
    dissipation: float,
    disk_radius: float,
    v_eps: float,
) -> tuple[float, float, float, float, float]:
    """Contact force and friction torque on a disk rubbing against a rigid stator ring centred at x = y = 0.

    With r = √(x²+y²), e_r = (x, y)/r, e_θ = (−y, x)/r and penetration p = r − δ > 0 (MODEL.md §8.2–8.3):

        P_N = max(k_r p^1.5 (1 + 1.5 α_r ṙ), 0),       ṙ = (x ẋ + y ẏ)/r
        P_T = f P_N tanh(v_rel / v_ε),                 v_rel = Ω r2 + (x ẏ − y ẋ)/r
        F   = −P_N e_r − P_T e_θ,                      M_z = −P_T r2

    Parameters
    ----------
    x, y : float
        Disk centre displacement relative to the stator centre (m).
    vx, vy : float
        Disk centre velocity (m/s).
    omega : float
        Spin speed Ω (rad/s); Ω > 0 rotates from +x towards +y.
    clearance : float
        Rotor–stator radial clearance δ (m).
    stiffness : float
        Hertz contact stiffness k_r (N/m^1.5).
    friction : float
        Coulomb friction coefficient f (dimensionless).
    dissipation : float
        Hunt–Crossley dissipation constant α_r (s/m).
    disk_radius : float
        Disk rim radius r2 (m), the lever arm of the friction force and the rim speed Ω r2.
    v_eps : float
        Regularisation speed of the friction sign (m/s), > 0 (MODEL.md uses 1e-3).

    Returns
    -------
    fx, fy : float
        Contact force on the disk (N).
    mz : float
        Friction torque about the spin axis on the disk (N m); negative (braking) for Ω > 0.
    normal_force : float
        P_N ≥ 0 (N).
    penetration : float
        p = r − δ (m), 0 when out of contact.

    Notes
    -----
    The paper writes the speed magnitude √(ẋ²+ẏ²) in the Hunt–Crossley factor; that is never negative and
    dissipates nothing on restitution, so the radial velocity is used instead (MODEL.md §8.2). Clipping P_N
    at 0 stops a fast separation from pulling the disk onto the stator. Torsional rim speed θ̇z r2 is not
    included.
    """
    r = math.hypot(x, y)
    # r > clearance ≥ 0 already excludes r == 0; the explicit test also covers a non-positive clearance.
    if r <= clearance or r == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    pen = r - clearance
    cos_t = x / r
    sin_t = y / r
    r_dot = cos_t * vx + sin_t * vy
    p_n = stiffness * pen * math.sqrt(pen) * (1.0 + 1.5 * dissipation * r_dot)
    p_n = max(p_n, 0.0)
    v_rel = omega * disk_radius + (cos_t * vy - sin_t * vx)
    p_t = friction * p_n * math.tanh(v_rel / v_eps)
    fx = -p_n * cos_t + p_t * sin_t
    fy = -p_n * sin_t - p_t * cos_t
    return fx, fy, -p_t * disk_radius, p_n, pen
