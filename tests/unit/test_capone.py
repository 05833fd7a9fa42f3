"""Capone short-bearing force, its equilibrium and linearisation, each against an independent result.

Independent references used here:
* Ocvirk's closed-form static forces (radial and tangential components in polar form);
* a direct quadrature of the short-bearing Reynolds equation with the Gümbel (p ≥ 0) condition, derived below;
* the squeeze-film damping of a centred short bearing;
* the numbers of MODEL.md §9.4–9.6 (computed with a separate prototype);
* the closed-form short-bearing coefficients of Friswell et al. (2010), written out from the book.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from rotor_rig.forces import (
    StaticEquilibrium,
    bushing_contact_force,
    capone_force,
    capone_static_equilibrium,
    force_scale,
    linear_bearing_force,
    linearized_coefficients,
)

# Paper bearing (MODEL.md §1.1)
MU = 0.018  # Pa s
R = 0.025  # m
L = 0.012  # m
C = 0.11e-3  # m
EPS_MAX = 0.995


def omega_of(rpm: float) -> float:
    return 2.0 * math.pi * rpm / 60.0


OM = omega_of(5200.0)
SIGMA = MU * OM * R * L**3 / (4.0 * C**2)


def force(
    x: float, y: float, vx: float, vy: float, omega: float = OM, eps_max: float = EPS_MAX
) -> np.ndarray:
    return np.array(capone_force(x, y, vx, vy, omega, MU, R, L, C, eps_max))


# ----------------------------------------------------------------------------------------------------------
# Independent short-bearing Reynolds solution
# ----------------------------------------------------------------------------------------------------------


def reynolds_force(x: float, y: float, vx: float, vy: float, omega: float) -> np.ndarray:
    """Film force on the journal by quadrature of the short-bearing Reynolds equation, Gümbel condition.

    Derivation. θ is measured in the inertial frame from +x towards +y (the spin sense). For a journal centre
    at (X, Y) the film thickness is h(θ) = C − X cos θ − Y sin θ (thinnest in the direction of the
    displacement; this is h = C(1 + ε cos(θ − ψ)) with the angle origin turned by π). The short-bearing
    Reynolds equation with the journal surface moving at ΩR and a stationary bush is

        ∂/∂z (h³ ∂p/∂z) = 6μ (Ω ∂h/∂θ + 2 ∂h/∂t),   p(z = ±L/2) = 0,

    with ∂h/∂θ = X sin θ − Y cos θ and ∂h/∂t = −Ẋ cos θ − Ẏ sin θ. h does not depend on z, so
    p = 3μ (Ω h_θ + 2 h_t) (z² − L²/4) / h³, and its axial integral is

        P(θ) = ∫ p dz = −μ L³ (Ω h_θ + 2 h_t) / (2 h³)   (N/m).

    p has the sign of P at every z, so the Gümbel condition p := max(p, 0) is P := max(P, 0). Pressure pushes
    the journal surface towards the journal centre, so F = −R ∫ max(P, 0) (cos θ, sin θ) dθ. The zeros of
    Ω h_θ + 2 h_t are located numerically (brentq on a grid), not from the closed-form α of MODEL.md §9.2.
    """

    def rate(t: float) -> float:
        return omega * (x * math.sin(t) - y * math.cos(t)) + 2.0 * (-vx * math.cos(t) - vy * math.sin(t))

    def axial_pressure(t: float) -> float:
        h = C - x * math.cos(t) - y * math.sin(t)
        return -MU * L**3 * rate(t) / (2.0 * h**3)

    grid = np.linspace(0.0, 2.0 * math.pi, 65)
    cuts = [0.0, 2.0 * math.pi]
    for a, b in zip(grid[:-1], grid[1:], strict=True):
        if rate(a) * rate(b) < 0.0:
            cuts.append(brentq(rate, a, b, xtol=1e-15, rtol=1e-15))
    cuts.sort()
    fx = fy = 0.0
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        if axial_pressure(0.5 * (a + b)) <= 0.0:
            continue
        opts = {"epsabs": 0.0, "epsrel": 1e-11, "limit": 400}
        fx -= R * quad(lambda t: axial_pressure(t) * math.cos(t), a, b, **opts)[0]
        fy -= R * quad(lambda t: axial_pressure(t) * math.sin(t), a, b, **opts)[0]
    return np.array([fx, fy])


# ----------------------------------------------------------------------------------------------------------
# Friswell et al. (2010) short-bearing coefficients
# ----------------------------------------------------------------------------------------------------------


def friswell_coefficients(eps: float) -> tuple[np.ndarray, np.ndarray]:
    """Dimensionless short-bearing stiffness [a] and damping [b] of Friswell et al. (2010), ch. 5.

    Written out from the book's closed forms (the classical Ocvirk-based coefficients), with h0 = ε:
    K = (W/C) [a], C = (W/(C Ω)) [b]. The book's frame has u horizontal and v along the load, the journal
    spinning from u towards v; that is our (x, y) frame turned by 180°, and a 2×2 tensor is unchanged by such
    a turn, so [a] and [b] compare entry by entry with our x, y matrices.
    """
    e = eps
    pi2 = math.pi**2
    s = math.sqrt(1.0 - e * e)
    a0 = 1.0 / (pi2 * (1.0 - e * e) + 16.0 * e * e) ** 1.5
    auu = a0 * 4.0 * (pi2 * (2.0 - e * e) + 16.0 * e * e)
    auv = a0 * math.pi * (pi2 * (1.0 - e * e) ** 2 - 16.0 * e**4) / (e * s)
    avu = -a0 * math.pi * (pi2 * (1.0 - e * e) * (1.0 + 2.0 * e * e) + 32.0 * e * e * (1.0 + e * e)) / (e * s)
    avv = a0 * 4.0 * (pi2 * (1.0 + 2.0 * e * e) + 32.0 * e * e * (1.0 + e * e) / (1.0 - e * e))
    buu = a0 * 2.0 * math.pi * s * (pi2 * (1.0 + 2.0 * e * e) - 16.0 * e * e) / e
    buv = -a0 * 8.0 * (pi2 * (1.0 + 2.0 * e * e) - 16.0 * e * e)
    bvv = a0 * 2.0 * math.pi * (pi2 * (1.0 - e * e) ** 2 + 48.0 * e * e) / (e * s)
    return np.array([[auu, auv], [avu, avv]]), np.array([[buu, buv], [buv, bvv]])


# ----------------------------------------------------------------------------------------------------------
# Force scale and static forces
# ----------------------------------------------------------------------------------------------------------


def test_force_scale_matches_model_number() -> None:
    """σ at 5200 rpm is 8.7487 N (MODEL.md §9.1), and equals μΩR L_b (R/C)² (L_b/2R)², the paper's form."""
    sigma = force_scale(OM, MU, R, L, C)
    assert sigma == pytest.approx(8.7487, abs=5e-5)
    assert sigma == pytest.approx(MU * OM * R * L * (R / C) ** 2 * (L / (2 * R)) ** 2, rel=1e-14)


@pytest.mark.parametrize("eps", [0.01, 0.2, 0.4134, 0.6, 0.8, 0.95, 0.99])
@pytest.mark.parametrize("phi", [0.0, 0.7, 2.0, -2.5, math.pi, -math.pi / 2])
def test_static_force_is_ocvirk(eps: float, phi: float) -> None:
    """At rest in the journal's own plane the force is Ocvirk's: f_r = −4ε²/(1−ε²)², f_t = +πε/(1−ε²)^1.5.

    The tangential component points along e_θ = (−sin φ, cos φ), i.e. in the direction of rotation.
    """
    f = force(eps * C * math.cos(phi), eps * C * math.sin(phi), 0.0, 0.0)
    e_r = np.array([math.cos(phi), math.sin(phi)])
    e_t = np.array([-math.sin(phi), math.cos(phi)])
    f_r = -SIGMA * 4.0 * eps**2 / (1.0 - eps**2) ** 2
    f_t = SIGMA * math.pi * eps / (1.0 - eps**2) ** 1.5
    scale = math.hypot(f_r, f_t)
    assert f @ e_r == pytest.approx(f_r, abs=1e-12 * scale)
    assert f @ e_t == pytest.approx(f_t, abs=1e-12 * scale)
    assert f @ e_t > 0.0


def _random_states(n: int, seed: int) -> list[tuple[float, float, float, float, float]]:
    rng = np.random.default_rng(seed)
    states = []
    for i in range(n):
        eps = rng.uniform(0.0, 0.95)
        phi = rng.uniform(-math.pi, math.pi)
        omega = (OM, omega_of(150.0), 0.0)[i % 3]
        # Squeeze speeds up to a few times C·Ω at 5200 rpm, so squeeze and wedge terms compete.
        vmax = (0.0, 0.3, 3.0)[(i // 3) % 3] * C * OM
        vx, vy = rng.uniform(-vmax, vmax, size=2)
        states.append((eps * C * math.cos(phi), eps * C * math.sin(phi), float(vx), float(vy), omega))
    return states


@pytest.mark.parametrize("state", _random_states(45, seed=20250911))
def test_force_matches_reynolds_quadrature(state: tuple[float, float, float, float, float]) -> None:
    """Capone's closed form equals a direct quadrature of the short-bearing Reynolds equation (π-film).

    Random positions (ε < 0.95, any angle), squeeze velocities from zero to 3·C·Ω, spin 5200 rpm, 150 rpm
    and 0.
    """
    x, y, vx, vy, omega = state
    ref = reynolds_force(x, y, vx, vy, omega)
    got = force(x, y, vx, vy, omega)
    scale = np.linalg.norm(ref)
    if scale == 0.0:
        np.testing.assert_array_equal(got, 0.0)
    else:
        np.testing.assert_allclose(got, ref, rtol=0.0, atol=1e-11 * scale)


@pytest.mark.parametrize("state", _random_states(12, seed=7))
def test_reversed_spin_matches_reynolds_quadrature(state: tuple[float, float, float, float, float]) -> None:
    """Outside the documented Ω ≥ 0 contract, the robust form still solves the same π-film problem for Ω < 0.

    MODEL.md §9.2 says to mirror coordinates for negative speed; the A*, B* form needs no mirroring because it
    never assumed a sign of Ω. This pins that fact so a future change that breaks it is noticed.
    """
    x, y, vx, vy, omega = state
    ref = reynolds_force(x, y, vx, vy, -omega)
    got = force(x, y, vx, vy, -omega)
    scale = np.linalg.norm(ref)
    np.testing.assert_allclose(got, ref, rtol=0.0, atol=1e-11 * max(scale, 1e-300))


@pytest.mark.parametrize("omega", [0.0, omega_of(100.0), OM])
@pytest.mark.parametrize("angle", [0.0, 1.0, math.pi / 2, 3.0, -2.2])
def test_squeeze_film_at_centre(omega: float, angle: float) -> None:
    """A centred journal moving with velocity V feels F = −π μ R L³ V / (2C³), whatever the spin."""
    speed = 2.5e-3  # m/s
    v = speed * np.array([math.cos(angle), math.sin(angle)])
    got = force(0.0, 0.0, v[0], v[1], omega)
    expected = -math.pi * MU * R * L**3 * v / (2.0 * C**3)
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(got, expected, rtol=0.0, atol=1e-13 * np.linalg.norm(expected))


def test_zero_flow_gives_zero_force() -> None:
    """N* = 0 (at rest and not spinning, or a squeeze that cancels the wedge) returns exactly zero, no NaN."""
    assert force(0.0, 0.0, 0.0, 0.0, 0.0).tolist() == [0.0, 0.0]
    assert force(0.3 * C, -0.2 * C, 0.0, 0.0, 0.0).tolist() == [0.0, 0.0]
    # A* = Ωx − 2ẏ = 0 and B* = Ωy + 2ẋ = 0: the journal whirls at Ω/2 about the centre, no net flow.
    # (x/C)·C need not round back to x, so A*, B* are zero only to rounding: the force is ~1e-16 N, against
    # film forces of order 10 N here, and must be finite.
    x, y = 0.4 * C, 0.1 * C
    f = force(x, y, -0.5 * OM * y, 0.5 * OM * x)
    assert np.all(np.isfinite(f)) and np.abs(f).max() < 1e-12


def test_force_is_linear_in_speed_and_velocity() -> None:
    """Scaling Ω and the velocity together scales the force (the Reynolds equation is linear in both)."""
    x, y, vx, vy = 0.5 * C, -0.3 * C, 1e-3, -4e-3
    np.testing.assert_allclose(force(x, y, 3 * vx, 3 * vy, 3 * OM), 3 * force(x, y, vx, vy, OM), rtol=1e-13)


# ----------------------------------------------------------------------------------------------------------
# Guards
# ----------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("ratio", [1.0, 1.0 + 1e-9, 1.0000001, 1.5, 1e3, 1e200])
def test_beyond_clearance_is_finite_and_scaled_to_eps_max(ratio: float) -> None:
    """For ε > eps_max the force is the one at ε = eps_max on the same ray, with the same velocity."""
    phi = 0.8
    direction = np.array([math.cos(phi), math.sin(phi)])
    got = force(*(ratio * C * direction), 2e-3, -1e-3)
    at_guard = force(*(EPS_MAX * C * direction), 2e-3, -1e-3)
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(got, at_guard, rtol=1e-12)


def test_guard_is_continuous() -> None:
    """Crossing ε = eps_max changes the force only by the change of the state."""
    phi = -2.0
    direction = np.array([math.cos(phi), math.sin(phi)])
    below = force(*(EPS_MAX * (1.0 - 1e-10) * C * direction), 1e-3, 2e-3)
    above = force(*(EPS_MAX * (1.0 + 1e-10) * C * direction), 1e-3, 2e-3)
    np.testing.assert_allclose(above, below, rtol=1e-6)


@pytest.mark.parametrize("v", [1e3, 1e9, 1e150, 1e300])
@pytest.mark.parametrize("omega", [0.0, OM, 1e6])
def test_huge_velocities_are_finite(v: float, omega: float) -> None:
    """Absurd velocities (a diverging integrator) still give finite numbers, never NaN."""
    for x, y in ((0.0, 0.0), (0.9 * C, 0.1 * C), (2.0 * C, -3.0 * C)):
        got = force(x, y, v, -0.7 * v, omega)
        assert np.all(np.isfinite(got)), (x, y, v, omega, got)


def test_eps_max_close_to_one_is_finite() -> None:
    """A guard just below 1 (ε = 1 − 1e-9) still gives finite forces."""
    assert np.all(np.isfinite(force(1.1 * C, 0.0, 0.0, 0.0, OM, eps_max=1.0 - 1e-9)))


# ----------------------------------------------------------------------------------------------------------
# Static equilibrium (MODEL.md §9.4)
# ----------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("load", "eps0", "psi_deg", "x_um", "y_um"),
    [(17.387, 0.4134, 59.97, 39.37, -22.76), (37.169, 0.5675, 48.73, 46.92, -41.17)],
)
def test_equilibrium_model_numbers(
    load: float, eps0: float, psi_deg: float, x_um: float, y_um: float
) -> None:
    """Bearing equilibria at 5200 rpm (MODEL.md §9.4), and the film there carries the load: F = (0, +W)."""
    eq = capone_static_equilibrium(load, OM, MU, R, L, C)
    assert isinstance(eq, StaticEquilibrium)
    assert eq.eccentricity_ratio == pytest.approx(eps0, abs=5e-5)
    assert math.degrees(eq.attitude_rad) == pytest.approx(psi_deg, abs=5e-3)
    assert eq.x * 1e6 == pytest.approx(x_um, abs=5e-3)
    assert eq.y * 1e6 == pytest.approx(y_um, abs=5e-3)
    np.testing.assert_allclose(force(eq.x, eq.y, 0.0, 0.0), [0.0, load], rtol=0.0, atol=1e-11 * load)


@pytest.mark.parametrize(
    ("rpm", "eps_node2", "eps_node13"),
    [
        (500, 0.790, 0.854),
        (1000, 0.709, 0.796),
        (2000, 0.603, 0.718),
        (3420, 0.501, 0.640),
        (6000, 0.383, 0.540),
        (8000, 0.321, 0.483),
    ],
)
def test_equilibrium_eccentricity_against_speed(rpm: float, eps_node2: float, eps_node13: float) -> None:
    """ε0 against speed for both bearings (MODEL.md §9.4), loads 17.387 N and 37.169 N."""
    for load, expected in ((17.387, eps_node2), (37.169, eps_node13)):
        eq = capone_static_equilibrium(load, omega_of(rpm), MU, R, L, C)
        assert eq.eccentricity_ratio == pytest.approx(expected, abs=5e-4)


@pytest.mark.parametrize(("rpm", "expected"), [(200, 0.907), (100, 0.934), (50, 0.953)])
def test_equilibrium_low_speed(rpm: float, expected: float) -> None:
    """Bearing 13 at low speed (MODEL.md §9.5) and force balance close to the bushing."""
    eq = capone_static_equilibrium(37.169, omega_of(rpm), MU, R, L, C)
    assert eq.eccentricity_ratio == pytest.approx(expected, abs=5e-4)
    got = force(eq.x, eq.y, 0.0, 0.0, omega_of(rpm))
    np.testing.assert_allclose(got, [0.0, 37.169], rtol=0.0, atol=1e-9 * 37.169)


def test_equilibrium_limits_and_errors() -> None:
    """No load: journal centred. Ω ≤ 0 or a negative load: ValueError."""
    eq = capone_static_equilibrium(0.0, OM, MU, R, L, C)
    assert (eq.x, eq.y, eq.eccentricity_ratio) == (0.0, 0.0, 0.0)
    for omega in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="omega"):
            capone_static_equilibrium(10.0, omega, MU, R, L, C)
    with pytest.raises(ValueError, match="load_n"):
        capone_static_equilibrium(-1.0, OM, MU, R, L, C)
    with pytest.raises(ValueError, match="clearance"):
        capone_static_equilibrium(1.0, OM, MU, R, L, 0.0)


# ----------------------------------------------------------------------------------------------------------
# Linearised coefficients (MODEL.md §9.6)
# ----------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("load", "k_ref", "c_ref"),
    [
        (17.387, [[3.643e5, 2.310e5], [-6.357e5, 3.675e5]], [[1170, -676.5], [-676.5, 2013]]),
        (37.169, [[7.200e5, 1.604e5], [-1.372e6, 1.204e6]], [[1537, -1349], [-1349, 4093]]),
    ],
)
def test_coefficients_model_numbers(load: float, k_ref: list, c_ref: list) -> None:
    """K and C at the 5200-rpm equilibria of both bearings, to the 4 digits MODEL.md §9.6 prints."""
    eq = capone_static_equilibrium(load, OM, MU, R, L, C)
    k, c = linearized_coefficients(eq.x, eq.y, OM, MU, R, L, C)
    assert k.shape == (2, 2)
    assert c.shape == (2, 2)
    np.testing.assert_allclose(k, k_ref, rtol=6e-4)
    np.testing.assert_allclose(c, c_ref, rtol=6e-4)


@pytest.mark.parametrize("load", [0.5, 4.0, 17.387, 37.169, 80.0, 300.0])
def test_coefficients_match_friswell_closed_form(load: float) -> None:
    """K·C/W and C·CΩ/W equal Friswell et al.'s short-bearing [a], [b] at the equilibrium ε (0.03 – 0.87)."""
    eq = capone_static_equilibrium(load, OM, MU, R, L, C)
    k, c = linearized_coefficients(eq.x, eq.y, OM, MU, R, L, C)
    a_ref, b_ref = friswell_coefficients(eq.eccentricity_ratio)
    a = k * C / load
    b = c * C * OM / load
    np.testing.assert_allclose(a, a_ref, rtol=0.0, atol=1e-8 * np.abs(a_ref).max())
    np.testing.assert_allclose(b, b_ref, rtol=0.0, atol=1e-8 * np.abs(b_ref).max())


def test_coefficients_need_spin() -> None:
    with pytest.raises(ValueError, match="omega"):
        linearized_coefficients(0.0, -0.3 * C, 0.0, MU, R, L, C)


# ----------------------------------------------------------------------------------------------------------
# Bushing penalty contact (MODEL.md §9.5 b) and the linear bearing
# ----------------------------------------------------------------------------------------------------------

K_C = 1e8  # N/m
C_C = 50.0  # N s/m
ONSET = 0.98


def bushing(x: float, y: float, vx: float, vy: float) -> np.ndarray:
    return np.array(bushing_contact_force(x, y, vx, vy, C, ONSET, K_C, C_C))


def test_bushing_inactive_inside_onset() -> None:
    for e in (0.0, 0.5 * C, ONSET * C):
        assert bushing(e * 0.6, -e * 0.8, 1.0, -3.0).tolist() == [0.0, 0.0]


def test_bushing_spring_and_damper() -> None:
    """Beyond the onset F = −(k (e − ε_c C) + c ė_r) e_r; tangential velocity ignored; never pulls outward."""
    e_r = np.array([0.6, -0.8])
    e_t = np.array([0.8, 0.6])
    pen = 2e-6  # m, spring force 200 N
    pos = (ONSET * C + pen) * e_r
    np.testing.assert_allclose(bushing(*pos, *(0.7 * e_t)), -200.0 * e_r, rtol=1e-9)
    np.testing.assert_allclose(bushing(*pos, *(0.1 * e_r + 0.7 * e_t)), -205.0 * e_r, rtol=1e-9)
    np.testing.assert_allclose(bushing(*pos, *(-1.0 * e_r)), -150.0 * e_r, rtol=1e-9)
    # Separating faster than k·pen/c = 4 m/s: clipped to zero instead of pulling the journal outward.
    assert bushing(*pos, *(-5.0 * e_r)).tolist() == [0.0, 0.0]


def test_linear_bearing_force() -> None:
    """F = −k X − c Ẋ, component by component."""
    fx, fy = linear_bearing_force(1e-5, -2e-5, 3e-3, 4e-3, 5e6, 200.0)
    assert fx == pytest.approx(-50.0 - 0.6, rel=1e-14)
    assert fy == pytest.approx(100.0 - 0.8, rel=1e-14)
