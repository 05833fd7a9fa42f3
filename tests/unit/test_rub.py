"""Rub-impact force of MODEL.md §8.2–8.3, each case checked against numbers worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotor_rig.forces import rub_force

DELTA = 0.45e-3  # m, stator clearance
K_R = 1.5e7  # N/m^1.5
FRICTION = 0.1
ALPHA = 0.16  # s/m
R2 = 0.075  # m
V_EPS = 1e-3  # m/s
OM = 2.0 * math.pi * 5200.0 / 60.0


def rub(
    x: float, y: float, vx: float, vy: float, omega: float = OM
) -> tuple[float, float, float, float, float]:
    return rub_force(x, y, vx, vy, omega, DELTA, K_R, FRICTION, ALPHA, R2, V_EPS)


def polar(r: float, phi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    e_r = np.array([math.cos(phi), math.sin(phi)])
    e_t = np.array([-math.sin(phi), math.cos(phi)])
    return r * e_r, e_r, e_t


@pytest.mark.parametrize("r", [0.0, 1e-9, 0.3e-3, DELTA])
def test_no_contact_inside_clearance(r: float) -> None:
    """r ≤ δ, including the centre r = 0, gives exactly zero for all five outputs, whatever the velocity."""
    pos, _, _ = polar(r, 1.1)
    assert rub(pos[0], pos[1], 3.0, -2.0) == (0.0, 0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("phi", [0.0, 0.9, 2.5, -1.7])
def test_hertz_normal_force_points_inward(phi: float) -> None:
    """p = 0.1 mm at rest without spin: P_N = 1.5e7 · (1e-4)^1.5 = 15 N along −e_r, no friction, no torque."""
    pos, e_r, _ = polar(DELTA + 1e-4, phi)
    fx, fy, mz, p_n, pen = rub(pos[0], pos[1], 0.0, 0.0, omega=0.0)
    assert pen == pytest.approx(1e-4, rel=1e-9)
    assert p_n == pytest.approx(15.0, rel=1e-9)
    np.testing.assert_allclose([fx, fy], -15.0 * e_r, rtol=0.0, atol=1e-12)
    assert mz == 0.0


def test_hunt_crossley_uses_radial_velocity() -> None:
    """ṙ = +0.1 m/s multiplies P_N by 1 + 1.5·0.16·0.1 = 1.024 (MODEL.md §8.2); a tangential one does not."""
    pos, e_r, e_t = polar(DELTA + 1e-4, 0.4)
    approach = rub(*pos, *(0.1 * e_r), omega=0.0)
    assert approach[3] == pytest.approx(15.36, rel=1e-9)
    recede = rub(*pos, *(-0.1 * e_r), omega=0.0)
    assert recede[3] == pytest.approx(15.0 * 0.976, rel=1e-9)
    # A pure tangential velocity of 2 m/s changes the sliding speed, not the normal force.
    sliding = rub(*pos, *(2.0 * e_t), omega=0.0)
    assert sliding[3] == pytest.approx(15.0, rel=1e-9)


def test_fast_separation_is_clipped() -> None:
    """ṙ = −10 m/s: 1 + 1.5·0.16·(−10) = −1.4 < 0, so P_N = 0 and no force (no sticking); p still reported."""
    pos, e_r, _ = polar(DELTA + 1e-4, -0.6)
    fx, fy, mz, p_n, pen = rub(*pos, *(-10.0 * e_r))
    assert (fx, fy, mz, p_n) == (0.0, 0.0, 0.0, 0.0)
    assert pen == pytest.approx(1e-4, rel=1e-9)


@pytest.mark.parametrize("phi", [0.0, 1.3, -2.9])
def test_friction_opposes_sliding_for_positive_spin(phi: float) -> None:
    """Ω > 0, no whirl: rim slides along +e_θ at Ω r2 ≈ 41 m/s ≫ v_ε, so s = 1.

    Friction on the disk is −f P_N e_θ (15 N · 0.1 = 1.5 N), and the torque is M_z = −f P_N r2 = −0.1125 N m.
    """
    pos, e_r, e_t = polar(DELTA + 1e-4, phi)
    fx, fy, mz, p_n, _ = rub(*pos, 0.0, 0.0)
    f = np.array([fx, fy])
    assert p_n == pytest.approx(15.0, rel=1e-9)
    assert f @ e_r == pytest.approx(-15.0, rel=1e-9)
    assert f @ e_t == pytest.approx(-1.5, rel=1e-9)
    assert mz == pytest.approx(-0.1125, rel=1e-9)


def test_whirl_enters_the_sliding_speed() -> None:
    """Ω = 0, disk centre moving along e_θ at 0.5 mm/s: v_rel = 5e-4 m/s, P_T = f P_N tanh(0.5)."""
    pos, _, e_t = polar(DELTA + 1e-4, 2.0)
    fx, fy, mz, p_n, _ = rub(*pos, *(5e-4 * e_t), omega=0.0)
    p_t = 0.1 * 15.0 * math.tanh(0.5)
    assert np.array([fx, fy]) @ e_t == pytest.approx(-p_t, rel=1e-9)
    assert mz == pytest.approx(-p_t * R2, rel=1e-9)
    # Backward whirl faster than the rim speed reverses the sliding, so friction pushes along +e_θ.
    backward = rub(*pos, *(-2.0 * R2 * OM * e_t))
    assert np.array(backward[:2]) @ e_t > 0.0
    assert backward[2] > 0.0


def test_matrix_form_of_paper_eq_35() -> None:
    """[Fx, Fy] = −(P_N/r) [[1, −f s], [f s, 1]] [x, y] with s = tanh(v_rel/v_ε) (MODEL.md §8.3)."""
    rng = np.random.default_rng(2025)
    for _ in range(50):
        r = DELTA + rng.uniform(1e-7, 5e-4)
        phi = rng.uniform(-math.pi, math.pi)
        x, y = r * math.cos(phi), r * math.sin(phi)
        vx, vy = rng.uniform(-0.05, 0.05, size=2)
        omega = rng.choice([0.0, OM])
        fx, fy, mz, p_n, pen = rub(x, y, vx, vy, omega)
        r_dot = (x * vx + y * vy) / r
        assert p_n == pytest.approx(
            max(K_R * (r - DELTA) ** 1.5 * (1.0 + 1.5 * ALPHA * r_dot), 0.0), rel=1e-12
        )
        s = math.tanh((omega * R2 + (x * vy - y * vx) / r) / V_EPS)
        expected = -(p_n / r) * np.array([[1.0, -FRICTION * s], [FRICTION * s, 1.0]]) @ np.array([x, y])
        np.testing.assert_allclose([fx, fy], expected, rtol=0.0, atol=1e-12 * max(p_n, 1e-300))
        assert mz == pytest.approx(-FRICTION * p_n * s * R2, rel=1e-12, abs=1e-300)
        assert pen == pytest.approx(r - DELTA, rel=1e-12)


def test_contact_is_continuous_at_the_stator() -> None:
    """Just outside δ the force is tiny (∝ p^1.5), so entering contact has no force jump."""
    pos, _, _ = polar(DELTA * (1.0 + 1e-9), 0.3)
    fx, fy, _, p_n, _ = rub(*pos, 0.01, 0.02)
    assert p_n < 1e-9
    assert math.hypot(fx, fy) < 1e-9
