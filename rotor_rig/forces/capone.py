"""Short journal bearing oil-film force after Capone (1991), Gümbel (half-Sommerfeld, π-film) condition.

The force law follows MODEL.md §9: the dimensionless Capone expressions, evaluated in the robust form of §9.2
(no arctan of a quotient, no sign functions), a radial guard at ``eps_max`` for ε → 1, the closed-form static
equilibrium of §9.4 and the finite-difference linearisation of §9.6. A penalty bushing contact (§9.5 b) lives
here as well because it only makes sense together with the film guard.

Conventions (MODEL.md §2): x horizontal, y vertical upward, the journal spins from +x towards +y for Ω > 0.
Positions are of the journal centre relative to the bearing centre; forces are those acting ON THE JOURNAL.

References
----------
Capone, G. (1991). Descrizione analitica del campo di forze fluidodinamico nei cuscinetti cilindrici
lubrificati. L'Energia Elettrica, no. 3, 105-110.
Ocvirk, F. W. (1952). Short-bearing approximation for full journal bearings. NACA TN 2808.
Friswell, M. I., Penny, J. E. T., Garvey, S. D., Lees, A. W. (2010). Dynamics of Rotating Machines, ch. 5.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from scipy.optimize import brentq

__all__ = [
    "StaticEquilibrium",
    "bushing_contact_force",
    "capone_force",
    "capone_static_equilibrium",
    "force_scale",
    "linearized_coefficients",
]


# (m/s) Upper bound on |(A*, B*)|·C/2 in capone_force; 1e100 m/s is far beyond any state worth simulating.
_FLOW_SPEED_CAP = 1e100


def force_scale(omega: float, viscosity: float, radius: float, length: float, clearance: float) -> float:
    """Force scale σ of the short-bearing model (MODEL.md §9.1).

    Parameters
    ----------
    omega : float
        Journal spin speed Ω (rad/s).
    viscosity : float
        Dynamic viscosity μ of the oil (Pa s).
    radius : float
        Journal radius R (m).
    length : float
        Bearing length L (m).
    clearance : float
        Radial clearance C (m).

    Returns
    -------
    float
        σ = μ Ω R L³ / (4 C²) (N); the dimensional force is σ times the dimensionless Capone force.

    Examples
    --------
    >>> round(force_scale(2 * math.pi * 5200 / 60, 0.018, 0.025, 0.012, 0.11e-3), 4)
    8.7487
    """
    return viscosity * omega * radius * length**3 / (4.0 * clearance**2)


@numba.njit(cache=True)
def capone_force(
    x: float,
    y: float,
    vx: float,
    vy: float,
    omega: float,
    viscosity: float,
    radius: float,
    length: float,
    clearance: float,
    eps_max: float,
) -> tuple[float, float]:
    """Oil-film force on the journal of a short plain bearing (Capone 1991, π-film), robust form.

    Implements MODEL.md §9.2 exactly: with ẋ = Ẋ/C, ẏ = Ẏ/C,
    A* = Ω x − 2ẏ, B* = Ω y + 2ẋ, N* = √(A*² + B*²), cos α = −A*/N*, sin α = −B*/N*,
    and F = k (3xV − sin α G − 2 cos α S, 3yV + cos α G − 2 sin α S) with k = −μRL³N*/(4C²(1−ε²)).

    Parameters
    ----------
    x, y : float
        Journal centre displacement relative to the bearing centre (m).
    vx, vy : float
        Journal centre velocity (m/s).
    omega : float
        Journal spin speed Ω (rad/s), Ω ≥ 0 (rotation from +x towards +y). The A*, B* form assumes no sign
        of Ω, and tests/unit/test_capone.py checks it against the Reynolds π-film for Ω < 0 as well.
    viscosity : float
        Dynamic viscosity μ (Pa s).
    radius : float
        Journal radius R (m).
    length : float
        Bearing length L (m).
    clearance : float
        Radial clearance C (m), > 0.
    eps_max : float
        Eccentricity guard, 0 < eps_max < 1. When ε = √(x²+y²)/C exceeds it, (x, y) is scaled radially to
        ε = eps_max for this evaluation only; the caller's state is untouched.

    Returns
    -------
    fx, fy : float
        Film force on the journal (N).

    Notes
    -----
    The force is zero when N* = 0 (no rotation-induced or squeeze flow); it is continuous there since
    |F| ∝ N*. At Ω = 0 the pure squeeze-film force remains. Every quantity stays finite for finite input:
    |w| ≤ ε ≤ eps_max < 1, s = √(1−ε²) ≥ √(1−eps_max²), and the flow speed |(A*, B*)|·C/2 is capped at
    1e100 m/s, a saturation that only a diverged state can reach.
    """
    # Work on e (m) rather than x/C first: x/C can overflow for absurd inputs, X·(eps_max/e) cannot.
    e = math.hypot(x, y)
    if e > eps_max * clearance:
        xs = eps_max * (x / e)
        ys = eps_max * (y / e)
    else:
        xs = x / clearance
        ys = y / clearance
    # A*·C/2 and B*·C/2 in m/s: halving keeps 2·v from overflowing, and N* is applied only at the end.
    a_h = 0.5 * omega * xs * clearance - vy
    b_h = 0.5 * omega * ys * clearance + vx
    n_h = math.hypot(a_h, b_h)
    if n_h == 0.0:
        return 0.0, 0.0
    # Unit vector (cos α, sin α) = −(A*, B*)/N*, bounded whatever the magnitude of the velocities.
    cos_a = -a_h / n_h
    sin_a = -b_h / n_h
    # The magnitude enters only through k below; capping it at a flow speed no physical state reaches keeps a
    # diverging integrator's state from producing inf (and inf·0 = NaN) instead of a huge finite force.
    n_h = min(n_h, _FLOW_SPEED_CAP)
    eps2 = xs * xs + ys * ys
    one_m = 1.0 - eps2
    s = math.sqrt(one_m)
    u = ys * cos_a - xs * sin_a
    w = xs * cos_a + ys * sin_a
    g = (2.0 / s) * (0.5 * math.pi + math.atan(u / s))
    v = (2.0 + u * g) / one_m
    sq = w / (1.0 - w * w)
    # k = −(μRL³/(4C²))·N*/(1−ε²) with N* = 2·n_h/C.
    k = -(viscosity * radius * length**3 / (2.0 * clearance**3)) * (n_h / one_m)
    fx = k * (3.0 * xs * v - sin_a * g - 2.0 * cos_a * sq)
    fy = k * (3.0 * ys * v + cos_a * g - 2.0 * sin_a * sq)
    return fx, fy


@numba.njit(cache=True)
def bushing_contact_force(
    x: float,
    y: float,
    vx: float,
    vy: float,
    clearance: float,
    onset_ratio: float,
    stiffness: float,
    damping: float,
) -> tuple[float, float]:
    """Penalty contact of the journal with the bushing (MODEL.md §9.5 b), a backstop to the ε guard.

    The contact is a no-tension Kelvin–Voigt law along the radial unit vector e_r = (x, y)/e:

        P = max(k (e − e_c) + c ė_r, 0),   e_c = onset_ratio · C,   ė_r = (x ẋ + y ẏ)/e,
        F = −P e_r.

    Parameters
    ----------
    x, y : float
        Journal centre displacement relative to the bearing centre (m).
    vx, vy : float
        Journal centre velocity (m/s).
    clearance : float
        Radial clearance C (m).
    onset_ratio : float
        Eccentricity ratio ε_c at which contact starts (MODEL.md suggests 0.98).
    stiffness : float
        Contact stiffness k_c (N/m), e.g. 1e8.
    damping : float
        Contact damping c_c (N s/m), acting on the radial velocity only.

    Returns
    -------
    fx, fy : float
        Contact force on the journal (N), zero while e ≤ onset_ratio · C.

    Notes
    -----
    Damping acts on the radial velocity only, so sliding along the bushing is not braked (no friction is
    modelled). Clipping P at zero keeps the force from ever pulling the journal outward (no adhesion) when it
    separates quickly; the damper power −c ė_r² ≤ 0 makes the law dissipative on approach and on restitution.
    """
    e = math.hypot(x, y)
    onset = onset_ratio * clearance
    # e > onset ≥ 0 also guarantees e > 0 below; the second test covers a non-positive onset.
    if e <= onset or e == 0.0:
        return 0.0, 0.0
    cx = x / e
    cy = y / e
    e_dot = cx * vx + cy * vy
    p = stiffness * (e - onset) + damping * e_dot
    p = max(p, 0.0)
    return -p * cx, -p * cy


@dataclass(frozen=True)
class StaticEquilibrium:
    """Static equilibrium of a short bearing under a vertical load along −y (MODEL.md §9.4).

    Attributes
    ----------
    x : float
        Horizontal journal centre position X0 = ε C sin ψ (m); positive for Ω > 0.
    y : float
        Vertical journal centre position Y0 = −ε C cos ψ (m); below the bearing centre.
    eccentricity_ratio : float
        ε0 = e/C (dimensionless), in [0, 1).
    attitude_rad : float
        Attitude angle ψ between the load line (−y) and the line of centres (rad), tan ψ = π√(1−ε²)/(4ε).
    """

    x: float
    y: float
    eccentricity_ratio: float
    attitude_rad: float


def _static_force_ratio(eps: float) -> float:
    """|f| = ε √(16ε² + π²(1−ε²)) / (1−ε²)² of the short bearing at rest (dimensionless)."""
    one_m = 1.0 - eps * eps
    return eps * math.sqrt(16.0 * eps * eps + math.pi**2 * one_m) / one_m**2


def capone_static_equilibrium(
    load_n: float, omega: float, viscosity: float, radius: float, length: float, clearance: float
) -> StaticEquilibrium:
    """Journal position that carries a vertical load W along −y at speed Ω (MODEL.md §9.4, closed form).

    Solves ε √(16ε² + π²(1−ε²)) / (1−ε²)² = W/σ for ε with Brent's method on (0, 1), then
    ψ = atan2(π√(1−ε²), 4ε), X0 = ε C sin ψ, Y0 = −ε C cos ψ.

    Parameters
    ----------
    load_n : float
        Load W carried by the bearing (N), ≥ 0, acting on the journal along −y.
    omega : float
        Journal spin speed Ω (rad/s), > 0.
    viscosity : float
        Dynamic viscosity μ (Pa s).
    radius : float
        Journal radius R (m).
    length : float
        Bearing length L (m).
    clearance : float
        Radial clearance C (m).

    Returns
    -------
    StaticEquilibrium
        Position (m), eccentricity ratio and attitude angle (rad).

    Raises
    ------
    ValueError
        If Ω ≤ 0 (the film carries no load at rest), W < 0, a geometric or fluid parameter is not a
        positive finite number, or W is so large that ε would be within 1e-12 of 1.
    """
    if not (math.isfinite(omega) and omega > 0.0):
        raise ValueError(
            f"omega = {omega!r}: must be a finite number > 0 (rad/s); a film at rest carries no load"
        )
    if not (math.isfinite(load_n) and load_n >= 0.0):
        raise ValueError(f"load_n = {load_n!r}: must be a finite number >= 0 (N)")
    for name, val in (
        ("viscosity", viscosity),
        ("radius", radius),
        ("length", length),
        ("clearance", clearance),
    ):
        if not (math.isfinite(val) and val > 0.0):
            raise ValueError(f"{name} = {val!r}: must be a finite number > 0 (SI units)")
    if load_n == 0.0:
        # Limit ε → 0: tan ψ → ∞, the journal sits at the centre and any small load is carried at ψ = 90°.
        return StaticEquilibrium(x=0.0, y=0.0, eccentricity_ratio=0.0, attitude_rad=0.5 * math.pi)
    target = load_n / force_scale(omega, viscosity, radius, length, clearance)
    eps_hi = 1.0 - 1e-12
    if _static_force_ratio(eps_hi) <= target:
        raise ValueError(
            f"load_n = {load_n!r}: W/sigma = {target:.6g} needs an eccentricity ratio above 1 - 1e-12"
        )
    eps = brentq(
        lambda e: _static_force_ratio(e) - target, 0.0, eps_hi, xtol=1e-15, rtol=4.0 * np.finfo(float).eps
    )
    psi = math.atan2(math.pi * math.sqrt(1.0 - eps * eps), 4.0 * eps)
    return StaticEquilibrium(
        x=eps * clearance * math.sin(psi),
        y=-eps * clearance * math.cos(psi),
        eccentricity_ratio=float(eps),
        attitude_rad=psi,
    )


def linearized_coefficients(
    x0: float,
    y0: float,
    omega: float,
    viscosity: float,
    radius: float,
    length: float,
    clearance: float,
    eps_max: float = 0.995,
) -> tuple[np.ndarray, np.ndarray]:
    """Linearised stiffness and damping of the film about a state at rest (MODEL.md §9.6).

    K_ij = −∂F_i/∂X_j and C_ij = −∂F_i/∂Ẋ_j at (x0, y0, 0, 0) by central differences with steps
    1e-6·C (position) and 1e-6·C·Ω (velocity).

    Parameters
    ----------
    x0, y0 : float
        Journal centre position about which to linearise (m), usually the static equilibrium.
    omega : float
        Journal spin speed Ω (rad/s), > 0.
    viscosity : float
        Dynamic viscosity μ (Pa s).
    radius : float
        Journal radius R (m).
    length : float
        Bearing length L (m).
    clearance : float
        Radial clearance C (m).
    eps_max : float, optional
        Eccentricity guard passed to :func:`capone_force`.

    Returns
    -------
    stiffness : numpy.ndarray
        2×2 K (N/m), rows and columns ordered (x, y).
    damping : numpy.ndarray
        2×2 C (N s/m), rows and columns ordered (x, y).

    Raises
    ------
    ValueError
        If Ω ≤ 0: at rest the force is not differentiable in the velocity off-centre (the half film flips with
        the squeeze direction), and the velocity step would be zero.
    """
    if not (math.isfinite(omega) and omega > 0.0):
        raise ValueError(f"omega = {omega!r}: must be a finite number > 0 (rad/s)")
    hx = 1e-6 * clearance
    hv = 1e-6 * clearance * omega

    def force(state: np.ndarray) -> np.ndarray:
        return np.array(capone_force(*state, omega, viscosity, radius, length, clearance, eps_max))

    base = np.array([x0, y0, 0.0, 0.0])
    # Columns 0, 1 perturb the position (→ K), columns 2, 3 the velocity (→ C).
    jac = np.empty((2, 4))
    for col, step in enumerate((hx, hx, hv, hv)):
        delta = np.zeros(4)
        delta[col] = step
        jac[:, col] = -(force(base + delta) - force(base - delta)) / (2.0 * step)
    return jac[:, :2].copy(), jac[:, 2:].copy()
