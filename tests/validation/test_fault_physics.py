"""Fault models of MODEL.md §16 against independent results.

Independent references:
* Stator offset (§16.1): the static equilibrium of Disk 2 pushed into an offset stator, solved here from the
  Hertz law k_r p^1.5 along d/|d| (d = rotor − stator centre) with Coulomb friction along e_θ, and the
  static compliance of node 14 from the full FE model on its linear supports; the contact fraction of a
  circular orbit (centre and radius from the linear statics and unbalance response) against the offset
  clearance circle, by plane geometry.
* Flexible stator (§16.2): the free ring's analytic damped response m_s ẍ + c_s ẋ + k_s (x − x_s0) = 0,
  ω_n = √(k_s/m_s), ζ = c_s/(2√(k_s m_s)); the eigenvalues of the reduced model's stator block; and
  Newton's second law for the ring through one impact: m_s Δv equals the impulse of the contact force
  (ground-truth normal force along d/|d|, friction along e_θ from the friction torque) plus that of its
  support.
* Unbalance change (§16.4): linearity. A step of the unbalance changes the 1X vector by the linear response
  to the difference (`rotor_rig.linear.unbalance_response`, the full FE model on the linearised film), and a
  phase step rotates it by the angle of e^{iΔβ} − 1 (MODEL.md §6.1).
* Bearing preload (§16.5): the closed-form short-bearing equilibrium (§9.4) for the magnitude of weight share
  plus preload, turned to the load's direction, verified here to balance the film force.
* Breathing crack (§16.6): the unit-load (virtual work) deflection of a simply supported Timoshenko beam,
  δ = ∫ M m/EI dz + ∫ V v/(κGA) dz, integrated by hand over the cracked element, whose EI and κGA fall by
  (1 − β) in the crack plane; the open-crack FE statics K − β K_ξ must agree to round-off. In the simulator
  the crack breathes quasi-statically at 30 rpm under gravity. On a run-up the 2X peak of Disk 1 lies at half
  the first critical speed (the oil-film peak of the 1X unbalance response, MODEL.md §15.4: 3520 rpm) and at
  the peak of a first-order harmonic analysis of the crack's 2X force on the linearised rotor.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.optimize as so

from rotor_rig import linear
from rotor_rig.config import load_config
from rotor_rig.faults import parse_faults
from rotor_rig.fe.assembly import X, Y, dof
from rotor_rig.fe.shaft import shear_coefficient
from rotor_rig.forces.capone import capone_force, capone_static_equilibrium
from rotor_rig.model import RotorModel, build_model
from rotor_rig.reduced_model import CRACK_DOFS, reduce_model
from rotor_rig.solver.simulator import Chunk, Simulator
from rotor_rig.speed import RPM, Hold, Ramp, SpeedProfile

NO_UNBALANCE = ["disk1.eccentricity=0", "disk2.eccentricity=0"]
LINEAR_SUPPORTS = ["bearing.model=linear"]  # isotropic 5e6 N/m, 1e3 N s/m: the rotor is linear off contact
RIGID = ["bearing.model=linear", "bearing.linear_stiffness=1e9"]


# -- helpers ------------------------------------------------------------------------------------------------
def harmonic(sim: Simulator, chunk: Chunk, node: int, order: int = 1) -> tuple[complex, complex]:
    """Complex amplitudes (a, b) of the ``order``·X component, x ≈ Re(a e^{i·order·φ}) and
    y ≈ Re(b e^{i·order·φ}), over the chunk (a whole number of revolutions at constant speed)."""
    x, y = sim.node_xy(chunk, node)
    e = np.exp(-1j * order * chunk.phase_rad)
    return 2 * np.mean((x - x.mean()) * e), 2 * np.mean((y - y.mean()) * e)


def semi_major(a: complex, b: complex) -> float:
    """Semi-major axis of the ellipse (Re(a e^{iφ}), Re(b e^{iφ})): the sum of its forward and backward
    circular parts, |a + ib|/2 + |a − ib|/2."""
    return (abs(a + 1j * b) + abs(a - 1j * b)) / 2


def lateral_compliance(model: RotorModel, node: int) -> float:
    """Static displacement of ``node`` per newton along x (isotropic linear supports: the same along y)."""
    b = model.config.bearing
    K = model.K.copy()
    for n in model.bearing_nodes:
        for k in (X, Y):
            K[dof(n, k), dof(n, k)] += b.linear_stiffness
    lat = model.lateral
    f = np.zeros(model.n_dof)
    f[dof(node, X)] = 1.0
    u = np.zeros(model.n_dof)
    u[lat] = np.linalg.solve(K[np.ix_(lat, lat)], f[lat])
    assert abs(u[dof(node, Y)]) < 1e-12 * abs(u[dof(node, X)])
    return float(u[dof(node, X)])


def beam_section(model: RotorModel) -> tuple[float, float]:
    """EI (N m²) and κGA (N) of the shaft."""
    s = model.config.shaft
    area = math.pi * s.diameter**2 / 4
    ei = s.youngs_modulus * math.pi * s.diameter**4 / 64
    kga = shear_coefficient(s.poisson, s.shear_formula) * s.youngs_modulus / (2 * (1 + s.poisson)) * area
    return ei, kga


def moment_shear(z: float, forces: list[tuple[float, float]], dist: float = 0.0) -> tuple[float, float]:
    """Bending moment and shear at z of upward point forces (F, z_F) and an upward distributed load ``dist``
    (N/m) from z = 0, summed over what lies left of z."""
    m = dist * z * z / 2 + sum(f * (z - zf) for f, zf in forces if zf <= z)
    v = dist * z + sum(f for f, zf in forces if zf <= z)
    return m, v


def unit_load_integral(lo: float, hi: float, load, unit, ei: float, kga: float) -> float:
    """∫ (M m/EI + V v/κGA) dz over [lo, hi], with no load point inside: the integrand is at most cubic,
    so 3-point Gauss–Legendre is exact. ``load`` and ``unit`` map z to (M, V)."""
    xg, wg = np.polynomial.legendre.leggauss(3)
    half = (hi - lo) / 2
    total = 0.0
    for x, w in zip(xg, wg, strict=True):
        z = lo + half * (x + 1)
        (m_l, v_l), (m_u, v_u) = load(z), unit(z)
        total += w * half * (m_l * m_u / ei + v_l * v_u / kga)
    return total


def unit_forces(model: RotorModel, z_load: float) -> list[tuple[float, float]]:
    """Upward unit load at z_load on the beam simply supported at the bearing nodes, with its reactions."""
    za, zb = (model.z[n - 1] for n in model.bearing_nodes)
    rb = -(z_load - za) / (zb - za)
    return [(-1.0 - rb, za), (rb, zb), (1.0, z_load)]


def crack_plane_k(reduced, theta: float) -> np.ndarray:
    """K_ξ(θ) = K0 + cos 2θ Kc + sin 2θ Ks, the cracked element's stiffness in the plane of a normal at θ."""
    K0, Kc, Ks = reduced.crack_stiffness
    return K0 + math.cos(2 * theta) * Kc + math.sin(2 * theta) * Ks


# -- stator offset (MODEL.md §16.1) ----------------------------------------------------------------------
def test_offset_stator_quasi_static_push_gives_hertz_force_along_offset_normal() -> None:
    """The stator, moved slowly (a 0.4-s fault ramp) to an offset into Disk 2, pushes it to the equilibrium
    r = r0 + g F(r − s): F = −k_r p^1.5 (n + f e_θ), n = d/|d|, e_θ = (−n_y, n_x), d = r − s, p = |d| − δ.

    Linear supports and no unbalance: away from the contact the rotor is linear and static, so r0 (the
    gravity position of node 14) and g (its compliance, 5.4e-7 m/N) are exact. At 1000 rpm the rim speed Ω r2
    = 7.9 m/s makes tanh(v_rel/v_ε) = 1. Tolerance 1e-4 of the force and 1e-3 of the push: the transient
    left after 2 s (measured 3e-5 of the force).
    """
    rpm = 1000.0
    offset = (-0.36e-3, 0.34e-3)  # up and to the left: the stator's wall meets Disk 2 at its lower right
    cfg = load_config(overrides=LINEAR_SUPPORTS + NO_UNBALANCE)
    model = build_model(cfg)
    sched = parse_faults(f"0.05:stator.offset_x={offset[0]}/0.4,0.05:stator.offset_y={offset[1]}/0.4")
    sim = Simulator(reduce_model(model), SpeedProfile.constant(rpm), params=sched.parameters_at(cfg, 0.0),
                    fs_hz=2000.0, rtol=1e-4)
    sched.apply(sim, cfg)
    first = sim.advance(0.01)
    sim.advance(1.99)
    last = sim.advance(0.01)

    q0 = linear.static_deflection(model, rpm)
    r0 = np.array([q0[dof(14, X)], q0[dof(14, Y)]])
    x0, y0 = sim.node_xy(first, 14)
    np.testing.assert_allclose([x0[0], y0[0]], r0, rtol=0, atol=1e-12)  # out of contact before the ramp
    g = lateral_compliance(model, 14)
    rub = cfg.rub
    s = np.array(offset)

    def contact_force(r: np.ndarray) -> tuple[np.ndarray, float]:
        d = r - s
        n = d / np.hypot(*d)
        p_n = rub.stiffness * max(np.hypot(*d) - rub.clearance, 0.0) ** 1.5
        return -p_n * (n + rub.friction * np.array([-n[1], n[0]])), p_n

    r_eq = so.fsolve(lambda r: r - r0 - g * contact_force(r)[0], r0, xtol=1e-14)
    f_eq, p_n_eq = contact_force(r_eq)
    assert 2.0 < p_n_eq < 6.0  # a real push: 3.6 N, 39 µm penetration

    x, y = sim.node_xy(last, 14)
    sx, sy = sim.stator_xy(last)
    np.testing.assert_array_equal(sx, offset[0])
    np.testing.assert_array_equal(sy, offset[1])
    truth = sim.contact(last)
    assert truth.in_contact.all()
    np.testing.assert_allclose(truth.normal_force_n[-1], p_n_eq, rtol=1e-4)
    push = np.array([x[-1], y[-1]]) - r0
    np.testing.assert_allclose(push, r_eq - r0, rtol=0, atol=1e-3 * np.hypot(*(r_eq - r0)))
    # The push is along the force: the offset normal, turned by the friction angle atan(f).
    d = np.array([x[-1], y[-1]]) - s
    turn = np.angle(complex(*push) / complex(*(-d)))
    assert abs(turn - math.atan(rub.friction)) < 2e-3
    np.testing.assert_allclose(truth.penetration_m[-1], np.hypot(*d) - rub.clearance, rtol=1e-9)
    assert np.all(truth.friction_torque_nm < 0.0)


def test_offset_stator_contact_fraction_follows_geometry() -> None:
    """A circular 1X orbit of radius a about c against a stator at s with clearance δ is in contact where
    |c + a u(θ) − s| > δ, i.e. cos(θ − α) > (δ² − |c − s|² − a²)/(2a|c − s|), α the direction of c − s: the
    fraction arccos(κ)/π per revolution, the arc centred on α.

    Linear isotropic supports make the orbit circular; c (gravity) and a (unbalance) come from the linear
    analyses, not from the run. A soft contact (k_r = 1e4 N/m^1.5, under 4 mN) leaves the orbit as it is.
    Tolerance 5e-3 on the fraction: one sample in 256 per revolution, plus the orbit's residual transient
    after 2 s (1e-4 of a; 1 % of a would move the fraction by 3e-3).
    """
    rpm = 3000.0
    s = 0.37e-3 * np.array([math.cos(math.radians(200.0)), math.sin(math.radians(200.0))])
    cfg = load_config(overrides=LINEAR_SUPPORTS + ["rub.stiffness=1e4", f"stator.offset_x={s[0]}",
                                                   f"stator.offset_y={s[1]}"])
    model = build_model(cfg)
    q0 = linear.static_deflection(model, rpm)
    c = np.array([q0[dof(14, X)], q0[dof(14, Y)]])
    a = float(linear.unbalance_response(model, [rpm], [14])[0, 0])
    delta = cfg.rub.clearance
    D = c - s
    kappa = (delta**2 - D @ D - a**2) / (2 * a * np.hypot(*D))
    assert -0.8 < kappa < 0.8  # a partial arc, well inside (−1, 1)
    fraction = math.acos(kappa) / math.pi

    fs_hz = 256 * rpm / 60
    sim = Simulator(reduce_model(model), SpeedProfile.constant(rpm), fs_hz=fs_hz)
    sim.advance(2.0)
    chunk = sim.advance(0.5)  # 25 revolutions
    x, y = sim.node_xy(chunk, 14)
    radius = np.hypot(x - c[0], y - c[1])
    np.testing.assert_allclose(radius, a, rtol=2e-3)  # circular, as the geometry assumes
    truth = sim.contact(chunk)
    per_rev = truth.in_contact.reshape(25, 256).mean(axis=1)
    assert abs(per_rev.mean() - fraction) < 5e-3, (per_rev.mean(), fraction)
    assert np.ptp(per_rev) <= 2 / 256  # the same arc every revolution
    # The arc faces away from the stator centre: towards α (20.9° here, not the 0° of a centred x offset).
    u = np.stack([x - c[0], y - c[1]])[:, truth.in_contact]
    centre = math.atan2(u[1].sum(), u[0].sum())
    assert abs(centre - math.atan2(D[1], D[0])) < 0.02


# -- flexible stator (MODEL.md §16.2) -----------------------------------------------------------------
RING = {"mass": 2.0, "stiffness": 5e7, "damping": 200.0}  # 796 Hz, ζ = 0.01


def ring_overrides(mass: float, stiffness: float, damping: float) -> list[str]:
    return [f"stator.mass={mass}", f"stator.stiffness={stiffness}", f"stator.damping={damping}"]


def test_stator_block_of_reduced_model() -> None:
    """The ring's two coordinates: mass, stiffness and damping on the diagonal, no coupling to the shaft,
    eigenvalues −ζω_n ± iω_n√(1−ζ²) twice."""
    red = reduce_model(build_model(load_config(overrides=ring_overrides(**RING))))
    assert red.has_flexible_stator
    st = [int(red.bidx[6]), int(red.bidx[7])]
    rest = np.setdiff1d(np.arange(red.n), st)
    for A, v in ((red.M, RING["mass"]), (red.K, RING["stiffness"]), (red.C, RING["damping"])):
        np.testing.assert_array_equal(A[np.ix_(st, st)], v * np.eye(2))
        assert np.abs(A[np.ix_(st, rest)]).max() == 0.0 and np.abs(A[np.ix_(rest, st)]).max() == 0.0
    assert np.abs(red.G[st]).max() == 0.0 and np.abs(red.T[:, st]).max() == 0.0
    M, K, C = (A[np.ix_(st, st)] for A in (red.M, red.K, red.C))
    state = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    wn = math.sqrt(RING["stiffness"] / RING["mass"])
    zeta = RING["damping"] / (2 * math.sqrt(RING["stiffness"] * RING["mass"]))
    root = -zeta * wn + 1j * wn * math.sqrt(1 - zeta**2)
    np.testing.assert_allclose(np.sort_complex(sla.eigvals(state)),
                               np.sort_complex([root, root, root.conjugate(), root.conjugate()]), rtol=1e-12)


def test_free_ring_natural_frequency_and_decay() -> None:
    """With rub off, the ring released 20 µm (x) and −10 µm (y) from its rest position (the offset, 0.2 mm)
    rings down as x0 e^{−ζω_n t}(cos ω_d t + ζω_n/ω_d sin ω_d t) about the offset.

    The frequency and damping are read from the samples by a Prony (AR(2)) fit, exact for sampled damped
    sinusoids. Tolerances: 1e-4 of x0 sample by sample and 1e-4 on f and ζ at rtol 1e-6 (measured 2e-5).
    """
    offset = 0.2e-3
    cfg = load_config(overrides=ring_overrides(**RING) + ["rub.enabled=false", f"stator.offset_x={offset}"])
    red = reduce_model(build_model(cfg))
    fs_hz = 51200.0
    sim = Simulator(red, SpeedProfile.constant(3000.0), fs_hz=fs_hz, rtol=1e-6)
    sx, sy = int(red.bidx[6]), int(red.bidx[7])
    q = sim.static_reduced_state(3000.0)[:red.n_lateral].copy()
    assert (q[sx], q[sy]) == (offset, 0.0)  # starts at rest
    x0, y0 = 20e-6, -10e-6
    q[sx] += x0
    q[sy] += y0
    sim.set_lateral_state(q, np.zeros(red.n_lateral))
    chunk = sim.advance(0.02)  # 16 periods
    wn = math.sqrt(RING["stiffness"] / RING["mass"])
    zeta = RING["damping"] / (2 * math.sqrt(RING["stiffness"] * RING["mass"]))
    wd, sigma = wn * math.sqrt(1 - zeta**2), zeta * wn
    t = chunk.t_s - chunk.t_s[0]
    free = np.exp(-sigma * t) * (np.cos(wd * t) + sigma / wd * np.sin(wd * t))
    xs, ys = sim.stator_xy(chunk)
    np.testing.assert_allclose(xs - offset, x0 * free, rtol=0, atol=1e-4 * x0)
    np.testing.assert_allclose(ys, y0 * free, rtol=0, atol=1e-4 * x0)
    # Prony: u[k+1] = c1 u[k] + c2 u[k−1]; roots z = e^{λ/fs}.
    u = xs - offset
    c1, c2 = np.linalg.lstsq(np.stack([u[1:-1], u[:-2]], axis=1), u[2:], rcond=None)[0]
    lam = np.log(np.roots([1.0, -c1, -c2]).astype(complex)) * fs_hz
    lam = lam[np.argmax(lam.imag)]
    np.testing.assert_allclose(abs(lam), wn, rtol=1e-4)  # |λ| = ω_n = √(k_s/m_s)
    np.testing.assert_allclose(-lam.real / abs(lam), zeta, rtol=1e-4)  # ζ = c_s/(2√(k_s m_s))


def test_single_impact_ring_momentum_equals_contact_impulse() -> None:
    """The ring, flying away from Disk 2 at 0.05 m/s with a 50-µm gap left, hits it once (13 ms, 25 N):
    m_s Δv = ∫ (P_N n + P_T e_θ) dt − ∫ (k_s (x_s − x_s0) + c_s ẋ_s) dt, with P_N the ground-truth normal
    force along n = d/|d| (d = rotor − ring centre) and P_T = −M_z/r2 from the ground-truth friction torque.

    A soft support (1e3 N/m, 5 N s/m: 3.6 Hz) so that the ring is nearly free; its impulse (5 % of the
    contact's) is included. Tolerance 1e-3 of the impulse: trapezoidal quadrature over the 51.2-kHz samples
    and the default solver tolerance (measured 3e-5).
    """
    ring = {"mass": 2.0, "stiffness": 1e3, "damping": 5.0}
    cfg = load_config(overrides=ring_overrides(**ring) + NO_UNBALANCE)
    red = reduce_model(build_model(cfg))
    rpm = 3000.0
    sim = Simulator(red, SpeedProfile.constant(rpm), fs_hz=51200.0)
    sx, sy = int(red.bidx[6]), int(red.bidx[7])
    q = sim.static_reduced_state(rpm)[:red.n_lateral].copy()
    v = np.zeros(red.n_lateral)
    q[sx], v[sx] = -0.35e-3, -0.05
    sim.set_lateral_state(q, v)
    chunk = sim.advance(0.015)
    truth = sim.contact(chunk)
    starts = np.flatnonzero(np.diff(truth.in_contact.astype(int)) == 1)
    ends = np.flatnonzero(np.diff(truth.in_contact.astype(int)) == -1)
    assert len(starts) == 1 and len(ends) == 1 and not truth.in_contact[[0, -1]].any()  # one impact
    assert truth.normal_force_n.max() > 10.0
    x, y = sim.node_xy(chunk, 14)
    xs, ys = sim.stator_xy(chunk)
    d = np.stack([x - xs, y - ys])
    n = d / np.hypot(*d)
    p_t = -truth.friction_torque_nm / cfg.disk2.radius
    on_ring = truth.normal_force_n * n + p_t * np.stack([-n[1], n[0]])
    vs = np.stack([chunk.v[:, sx], chunk.v[:, sy]])
    support = -ring["stiffness"] * np.stack([xs, ys]) - ring["damping"] * vs
    impulse = np.trapezoid(on_ring, chunk.t_s, axis=1)
    change = ring["mass"] * (vs[:, -1] - vs[:, 0])
    np.testing.assert_allclose(change, impulse + np.trapezoid(support, chunk.t_s, axis=1), rtol=0,
                               atol=1e-3 * np.hypot(*impulse))
    assert impulse[0] > 0.1  # the ring is thrown back towards +x: it bounced
    np.testing.assert_allclose(p_t[truth.in_contact] / truth.normal_force_n[truth.in_contact],
                               cfg.rub.friction, rtol=1e-9)  # sliding throughout: tanh(v_rel/v_ε) = 1


# -- unbalance change (MODEL.md §16.4) ----------------------------------------------------------------
E_SMALL = 2e-6  # m; Disk 1 and Disk 2 at 2 µm, the journals move under 2 µm: the film is linear to 1e-3


def _one_x_change(step: str, rpm: float, nodes: tuple[int, ...]) -> np.ndarray:
    """(a, b) of the 1X change at ``nodes`` across a step at 1.2 s, each side settled (20 revolutions)."""
    cfg = load_config(overrides=["rub.enabled=false", f"disk1.eccentricity={E_SMALL}",
                                 f"disk2.eccentricity={E_SMALL}"])
    sched = parse_faults(f"1.2:{step}")
    sim = Simulator(reduce_model(build_model(cfg)), SpeedProfile.constant(rpm),
                    params=sched.parameters_at(cfg, 0.0), fs_hz=4000.0)
    assert sched.apply(sim, cfg) == 1
    t_rev = 60.0 / rpm
    sim.advance(1.2 - 20 * t_rev)
    before = sim.advance(20 * t_rev)
    sim.advance(0.6)
    after = sim.advance(20 * t_rev)
    return np.array([np.subtract(harmonic(sim, after, n), harmonic(sim, before, n)) for n in nodes])


def test_unbalance_step_changes_1x_by_linear_response_of_difference() -> None:
    """Blade loss on Disk 2 (eccentricity 2 → 6 µm) and a 90° shift of its unbalance, at 2000 rpm on the oil
    film: at the four probe nodes the 1X change is the linear unbalance response to the difference, 4 µm at
    0° and 2√2 µm at 135° (e^{iπ/2} − 1 = √2 e^{i3π/4}); the second change is the first turned by 135° and
    scaled by 1/√2.

    Tolerance 2e-3: the film's nonlinearity over the motion (measured ≤ 7e-4 here; 7e-2 at ten times the
    eccentricities) and the 2-kHz reduction.
    """
    rpm, nodes = 2000.0, (2, 8, 13, 14)
    size_step = _one_x_change(f"disk2.eccentricity={3 * E_SMALL}", rpm, nodes)
    phase_step = _one_x_change("disk2.phase_deg=90", rpm, nodes)
    for change, e, phase in ((size_step, 2 * E_SMALL, 0.0), (phase_step, math.sqrt(2) * E_SMALL, 135.0)):
        diff = build_model(load_config(overrides=["disk1.eccentricity=0", f"disk2.eccentricity={e}",
                                                  f"disk2.phase_deg={phase}"]))
        ref = linear.unbalance_response(diff, [rpm], nodes)[0]
        got = np.array([semi_major(a, b) for a, b in change])
        np.testing.assert_allclose(got, ref, rtol=2e-3)
    np.testing.assert_allclose(phase_step, size_step * (np.exp(0.5j * np.pi) - 1) / 2, rtol=0,
                               atol=2e-3 * np.abs(size_step).max())


# -- bearing preload (MODEL.md §16.5) -----------------------------------------------------------------
def test_preload_moves_journals_to_capone_equilibrium_of_weight_plus_preload() -> None:
    """100 N at 0° on journal 1 and 60 N at 135° on journal 2, switched on at 0.1 s (a fault step) at
    3000 rpm: each journal settles where its film carries the weight share (statics) plus its preload.

    Reference: the §9.4 closed form for the load's magnitude |L|, L = (P cos α, P sin α − W), turned from −y
    to L's direction (the short-bearing film is isotropic); checked here to balance the film force. A 0.2-µm
    unbalance keeps the orbit tiny (second-order mean shift ~1e-6 C). Tolerance 5e-4 C (0.055 µm): the
    residual transient and the solver's rtol 1e-2 (measured 1e-4 C).
    """
    rpm = 3000.0
    preloads = {1: (100.0, 0.0), 2: (60.0, 135.0)}
    cfg = load_config(overrides=["rub.enabled=false", "disk1.eccentricity=2e-7", "disk2.eccentricity=2e-7",
                                 "bearing1.preload_angle_deg=0", "bearing2.preload_angle_deg=135"])
    model = build_model(cfg)
    sched = parse_faults("0.1:bearing1.preload_n=100,0.1:bearing2.preload_n=60")
    sim = Simulator(reduce_model(model), SpeedProfile.constant(rpm), params=sched.parameters_at(cfg, 0.0),
                    fs_hz=5000.0)
    sched.apply(sim, cfg)
    start = sim.advance(0.1)
    sim.advance(0.5)
    settled = sim.advance(25 * 60.0 / rpm)
    b = cfg.bearing
    omega = rpm * RPM
    weight = model.static_bearing_loads()
    vectors = [(p * math.cos(math.radians(a)), p * math.sin(math.radians(a))) for p, a in preloads.values()]
    states = linear.bearing_states(model, rpm, preloads=vectors)
    for j, node in enumerate(model.bearing_nodes):
        (px, py) = vectors[j]
        lx, ly = px, py - weight[j]
        eq = capone_static_equilibrium(math.hypot(lx, ly), omega, b.viscosity, b.radius, b.length,
                                       b.clearance)
        turn = math.atan2(ly, lx) + 0.5 * math.pi
        xe = eq.x * math.cos(turn) - eq.y * math.sin(turn)
        ye = eq.x * math.sin(turn) + eq.y * math.cos(turn)
        fx, fy = capone_force(xe, ye, 0.0, 0.0, omega, b.viscosity, b.radius, b.length, b.clearance,
                              b.eps_max)
        np.testing.assert_allclose([fx, fy], [-lx, -ly], rtol=0, atol=1e-9 * math.hypot(lx, ly))
        x, y = sim.node_xy(settled, node)
        np.testing.assert_allclose([x.mean(), y.mean()], [xe, ye], rtol=0, atol=5e-4 * b.clearance)
        np.testing.assert_allclose([states[j].x, states[j].y], [xe, ye], rtol=0, atol=1e-6 * b.clearance)
        x0, y0 = sim.node_xy(start, node)
        assert math.hypot(xe - x0[-1], ye - y0[-1]) > 0.1 * b.clearance  # it really moved (13-52 µm)


# -- breathing crack (MODEL.md §16.6) -----------------------------------------------------------------
@pytest.mark.parametrize(("element", "normal_deg"), [(8, -90.0), (8, -60.0), (7, 90.0), (7, 0.0), (4, -90.0)])
def test_open_crack_static_deflection_against_unit_load(element: int, normal_deg: float) -> None:
    """100 N down at Disk 1 (node 8) of the shaft simply supported at the bearing nodes, the crack open
    (K − β K_ξ, β = 0.3) with its normal at θ: along the normal the deflection grows by
    (1/(1−β) − 1) ∫_element (M m/EI + V v/κGA) dz, across it not at all (bending in the two planes of an
    isotropic shaft decouples). The Timoshenko element is exact at the nodes, so the FE statics and the
    reduced model (node 8 and the journals are boundary coordinates) agree to round-off (1e-9).
    """
    beta, load = 0.3, 100.0
    model = build_model(load_config(overrides=[f"crack.element={element}", f"crack.stiffness_loss={beta}"]))
    red = reduce_model(model)
    theta = math.radians(normal_deg)
    Kxi = crack_plane_k(red, theta)
    ei, kga = beam_section(model)
    za, zb = (model.z[n - 1] for n in model.bearing_nodes)
    zp = model.z[8 - 1]
    ze0, ze1 = model.z[element - 1], model.z[element]
    unit = unit_forces(model, zp)

    def under_unit(z: float) -> tuple[float, float]:
        return moment_shear(z, unit)

    cuts = sorted({za, zb, zp})
    base = sum(unit_load_integral(lo, hi, under_unit, under_unit, ei, kga)
               for lo, hi in zip(cuts[:-1], cuts[1:], strict=True))
    extra = (1 / (1 - beta) - 1) * unit_load_integral(ze0, ze1, under_unit, under_unit, ei, kga)
    n = np.array([math.cos(theta), math.sin(theta)])
    force = np.array([0.0, -load])
    hand = base * force + extra * (force @ n) * n

    lat = model.lateral
    pos = {g: i for i, g in enumerate(lat)}
    cdofs = [dof(nd, k) for nd in (element, element + 1) for k in CRACK_DOFS]
    K = model.K.copy()
    K[np.ix_(cdofs, cdofs)] -= beta * Kxi
    f = np.zeros(model.n_dof)
    f[dof(8, Y)] = -load
    supports = {pos[dof(nd, k)]: 0.0 for nd in model.bearing_nodes for k in (X, Y)}
    u = linear.solve_with_prescribed(K[np.ix_(lat, lat)], f[lat], supports)
    fe = np.array([u[pos[dof(8, X)]], u[pos[dof(8, Y)]]])
    np.testing.assert_allclose(fe, hand, rtol=0, atol=1e-9 * abs(extra * load) + 1e-12 * abs(base * load))
    assert abs(extra) > 0.02 * abs(base)  # a visible effect

    if 8 in (element, element + 1):
        nl, ci = red.n_lateral, red.crack_index
        Kr = red.K[:nl, :nl].copy()
        Kr[np.ix_(ci, ci)] -= beta * Kxi
        fr = np.zeros(nl)
        at = 0 if element == 8 else len(CRACK_DOFS)  # node 8 first or second in the element
        node8 = [ci[at + CRACK_DOFS.index(X)], ci[at + CRACK_DOFS.index(Y)]]
        fr[node8[1]] = -load
        ur = linear.solve_with_prescribed(Kr, fr, {int(red.bidx[j]): 0.0 for j in range(4)})
        np.testing.assert_allclose(ur[node8], fe, rtol=0, atol=1e-9 * abs(base * load))


def gravity_moment_shear(model: RotorModel):
    """z ↦ (M, V) of gravity on the shaft simply supported at the bearing nodes (shaft weight from z = 0, both
    disks; reactions by statics), upward-positive as in `moment_shear`."""
    cfg = model.config
    s, g = cfg.shaft, cfg.gravity.g
    length = s.n_elements * s.element_length
    q = s.density * math.pi * s.diameter**2 / 4 * g
    za, zb = (model.z[n - 1] for n in model.bearing_nodes)
    disks = [(-d.mass * g, model.z[d.node - 1]) for d in (cfg.disk1, cfg.disk2)]
    rb = (q * length * (length / 2 - za) - sum(f * (z - za) for f, z in disks)) / (zb - za)
    ra = q * length - sum(f for f, _ in disks) - rb
    weight = [(ra, za), (rb, zb), *disks]
    return lambda z: moment_shear(z, weight, -q)


@pytest.mark.parametrize(("element", "node"), [
    (8, 8),  # mid-span, sagging: tension at the bottom
    (13, 14),  # between bearing 2 and the overhung Disk 2, hogging: tension at the top
])
def test_breathing_crack_under_gravity_quasi_static(element: int, node: int) -> None:
    """At 30 rpm on rigid supports a crack (β = 0.3) breathes slowly under gravity. It is open when its normal
    points to the tension side of the element's static bending (Mayes & Davies): down where gravity's moment
    sags the element (M > 0 here), up where it hogs it (M < 0: elements 1 and 12–14, next to and on the
    overhang). γ is chosen so that the crack is closed at φ = 0 (normal towards the compressed side) and fully
    open at φ = π; θ_open = ∓π/2 is the tension side, f = (1 + cos(φ + γ − θ_open))/2. The run must follow
    the FE statics of K − β f(φ) K_ξ(φ + γ) all revolution long, and at φ = π the node must have moved by the
    unit-load extra deflection of gravity's moment over the open element.

    Starting closed, the run starts in equilibrium and the crack opens without exciting the rotor; the
    dynamic error is (2Ω/ω_1)² ≈ 3e-4 (1-Hz breathing, 60.6-Hz first mode). Tolerance 1e-3 of the extra
    deflection, at rtol 1e-6 (measured 2.6e-4 at element 8). Both crack nodes are boundary coordinates, so
    the reduction is exact at ``node``.
    """
    beta, rpm = 0.3, 30.0
    probe = RIGID + NO_UNBALANCE + ["rub.enabled=false", f"crack.element={element}"]
    model = build_model(load_config(overrides=probe))
    gravity = gravity_moment_shear(model)
    z_mid = (model.z[element - 1] + model.z[element]) / 2
    theta_open = -0.5 * math.pi if gravity(z_mid)[0] > 0 else 0.5 * math.pi
    gamma_deg = math.degrees(theta_open + math.pi)
    cfg = load_config(overrides=probe + [f"crack.stiffness_loss={beta}", f"crack.angle_deg={gamma_deg}"])
    model = build_model(cfg)
    red = reduce_model(model)
    sim = Simulator(red, SpeedProfile.constant(rpm), fs_hz=256 * rpm / 60, rtol=1e-6)
    chunk = sim.advance(60.0 / rpm)
    xn, yn = sim.node_xy(chunk, node)
    np.testing.assert_allclose(chunk.phase_rad[128], math.pi, rtol=1e-12)

    ei, kga = beam_section(model)
    unit = unit_forces(model, model.z[node - 1])
    extra_up = (1 / (1 - beta) - 1) * unit_load_integral(
        model.z[element - 1], model.z[element], gravity, lambda z: moment_shear(z, unit), ei, kga)
    assert abs(extra_up) > 1e-7  # 5.3 µm down at Disk 1 (element 8), 0.19 µm down at Disk 2 (element 13)
    np.testing.assert_allclose(yn[128] - yn[0], extra_up, rtol=1e-3)
    assert abs(xn[128] - xn[0]) < 1e-3 * abs(extra_up)

    # The whole revolution against the FE statics with the breathing stiffness.
    lat = model.lateral
    pos = {gd: i for i, gd in enumerate(lat)}
    cdofs = [dof(nd, k) for nd in (element, element + 1) for k in CRACK_DOFS]
    Kb = model.K.copy()
    for nd in model.bearing_nodes:
        for k in (X, Y):
            Kb[dof(nd, k), dof(nd, k)] += cfg.bearing.linear_stiffness
    for i in range(0, len(chunk.t_s), 16):
        theta = chunk.phase_rad[i] + math.radians(gamma_deg)
        f_open = (1 + math.cos(theta - theta_open)) / 2
        K = Kb.copy()
        K[np.ix_(cdofs, cdofs)] -= beta * f_open * crack_plane_k(red, theta)
        u = np.linalg.solve(K[np.ix_(lat, lat)], model.f_gravity[lat])
        np.testing.assert_allclose([xn[i], yn[i]], [u[pos[dof(node, X)]], u[pos[dof(node, Y)]]], rtol=0,
                                   atol=1e-3 * abs(extra_up))


@functools.cache
def first_critical_rpm() -> float:
    """Peak of Disk 1's linear 1X unbalance response on the nominal rotor (oil film linearised at each
    speed, 10-rpm grid): the first critical speed of MODEL.md §15.4 (3520 rpm with Disk 1 at node 8)."""
    speeds = np.arange(3000.0, 4001.0, 10.0)
    response = linear.unbalance_response(build_model(load_config()), speeds, [8])[:, 0]
    return float(speeds[np.argmax(response)])


def crack_2x_linear(model: RotorModel, element: int, beta: float, speeds: np.ndarray) -> np.ndarray:
    """Disk 1's 2X semi-major axis from a first-order harmonic analysis of the breathing crack.

    The open-crack force β f(φ) K_ξ(φ + γ) q_s on the static deflection q_s has a 2X part F2 (its 2X Fourier
    coefficient over one revolution); the rotor on the film linearised at Ω answers with
    [K' + K_b − (2Ω)² M + 2iΩ (C + C_b + Ω G)] q2 = F2. K' = K − β K0/2 is the revolution-averaged cracked
    stiffness (f K_ξ averages to K0/2), which also gives q_s (journals at their §9.4 equilibria).
    """
    red_k = reduce_model(model).crack_stiffness
    cdofs = [dof(nd, k) for nd in (element, element + 1) for k in CRACK_DOFS]
    lat = model.lateral
    pos = {g: i for i, g in enumerate(lat)}
    ix = np.ix_(lat, lat)
    K_avg = model.K.copy()
    K_avg[np.ix_(cdofs, cdofs)] -= beta * red_k[0] / 2
    gamma = math.radians(model.config.crack.angle_deg)
    phis = 2 * np.pi * np.arange(64) / 64
    out = []
    for rpm in speeds:
        states = linear.bearing_states(model, rpm)
        journals = {pos[dof(st.node, k)]: v for st in states for k, v in ((X, st.x), (Y, st.y))}
        q_s = np.zeros(model.n_dof)
        q_s[lat] = linear.solve_with_prescribed(K_avg[ix], model.f_gravity[lat], journals)
        F2 = np.zeros(8, dtype=complex)
        for phi in phis:
            th = phi + gamma
            kxi = red_k[0] + math.cos(2 * th) * red_k[1] + math.sin(2 * th) * red_k[2]
            F2 += beta * (1 + math.cos(th + math.pi / 2)) / 2 * (kxi @ q_s[cdofs]) * np.exp(-2j * phi)
        F2 *= 2 / len(phis)
        Kb = np.zeros_like(model.K)
        Cb = np.zeros_like(model.K)
        for st in states:
            jd = [dof(st.node, X), dof(st.node, Y)]
            Kb[np.ix_(jd, jd)] += st.K
            Cb[np.ix_(jd, jd)] += st.C
        w = rpm * RPM
        Z = (K_avg + Kb)[ix] - (2 * w) ** 2 * model.M[ix] + 2j * w * ((model.C + Cb)[ix] + w * model.G[ix])
        F = np.zeros(len(lat), dtype=complex)
        F[[pos[g] for g in cdofs]] = F2
        q2 = np.linalg.solve(Z, F)
        out.append(semi_major(q2[pos[dof(8, X)]], q2[pos[dof(8, Y)]]))
    return np.array(out)


@pytest.mark.parametrize("beta", [0.1, 0.3])
def test_crack_2x_resonance_at_half_first_critical_on_run_up(beta: float) -> None:
    """A run-up 1400 → 2200 rpm at 100 rpm/s, crack at element 8 (next to Disk 1), no unbalance: Disk 1's 2X
    (8-revolution windows) peaks at half the first critical (3520/2 = 1760 rpm) and where the first-order
    harmonic analysis of the crack peaks (1780–1790 rpm), with about that amplitude.

    The first critical is the oil-film 1X peak (MODEL.md §15.4), not the first 1X crossing of the damped
    Campbell diagram (`linear.critical_speeds`: 2617 rpm, a film mode at ζ = 0.22 that gives no peak on a
    run-up). Tolerances: 3 % on the peak speed against Ω_c/2 (the 2X line meets the mode at the 60-Hz
    frequency it has at half speed, not at Ω_c; measured 1.6–2.3 %), 1.5 % against the harmonic analysis
    (window averaging and the run-up's lag, 0.8 %); amplitude within β (the analysis is first order in β:
    measured +3 % at β = 0.1, +19 % at 0.3). The peak stands 3× above the 2X at both ends of the run-up.
    """
    element, lo, hi = 8, 1400.0, 2200.0
    cfg = load_config(overrides=NO_UNBALANCE + ["rub.enabled=false", f"crack.element={element}",
                                                f"crack.stiffness_loss={beta}"])
    model = build_model(cfg)
    profile = SpeedProfile.from_segments([Hold(lo, 0.3), Ramp(hi, 100.0)])
    sim = Simulator(reduce_model(model), profile, fs_hz=2000.0)
    chunk = sim.advance(profile.duration_s)
    x, y = sim.node_xy(chunk, 8)
    revolution = np.floor(chunk.phase_rad / (2 * np.pi)).astype(int)
    speed, amp = [], []
    for r0 in range(10, int(revolution.max()) - 8, 2):
        m = (revolution >= r0) & (revolution < r0 + 8)
        e = np.exp(-2j * chunk.phase_rad[m])
        a, b = 2 * np.mean((x[m] - x[m].mean()) * e), 2 * np.mean((y[m] - y[m].mean()) * e)
        speed.append(chunk.speed_rad_s[m].mean() / RPM)
        amp.append(semi_major(a, b))
    speed, amp = np.array(speed), np.array(amp)
    k = int(np.argmax(amp))
    assert amp[k] > 3 * amp[0] and amp[k] > 3 * amp[-1]

    half = first_critical_rpm() / 2
    assert abs(speed[k] / half - 1) < 0.03, (speed[k], half)
    grid = np.arange(1700.0, 1900.0, 5.0)
    lin = crack_2x_linear(model, element, beta, grid)
    j = int(np.argmax(lin))
    assert abs(speed[k] / grid[j] - 1) < 0.015, (speed[k], grid[j])
    assert abs(amp[k] / lin[j] - 1) < beta, (amp[k], lin[j])

