"""Static loads and sag of the rotor against hand statics and beam theory.

Independent references:
* Lever-rule statics of a two-support beam: the uniform shaft weight acts at its centre (z = 0.35 m), the
  disk weights at their nodes; R13 = Σ W_i (z_i − z_2)/(z_13 − z_2), R2 = W − R13.
* MODEL.md §15.2 reactions for Disk-1 nodes 3..12 (prototype numbers, 3 decimals).
* Total weight 54.556 N (MODEL.md §1.1), and the rotor mass ρAL + m1 + m2.
* Timoshenko beam deflection by the unit-load (virtual work) method, δ = ∫ M m/EI dz + ∫ V v/(κGA) dz,
  integrated exactly (Gauss–Legendre between load points) on the statically determinate overhung beam
  (rigid supports). The FE element reproduces the exact static solution at the nodes (consistent loads,
  shape functions that solve the homogeneous Timoshenko equations), so both must agree to round-off.
* MODEL.md §15.2 sag: Disk 1 57.2 µm down, Disk 2 14.1 µm up, on rigid (1e9 N/m) supports.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotor_rig import linear
from rotor_rig.config import load_config
from rotor_rig.fe.assembly import Y, dof
from rotor_rig.fe.shaft import shear_coefficient
from rotor_rig.model import build_model

G_ACC = 9.81
REACTIONS = {  # MODEL.md §15.2
    3: (28.312, 26.244), 4: (26.127, 28.429), 5: (23.942, 30.614), 6: (21.757, 32.799),
    7: (19.572, 34.984), 8: (17.387, 37.169), 9: (15.202, 39.354), 10: (13.017, 41.539),
    11: (10.832, 43.724), 12: (8.648, 45.909),
}
RIGID = ["bearing.model=linear", "bearing.linear_stiffness=1e9", "damping.rayleigh_a=0",
         "damping.rayleigh_b=0"]


def hand_reactions(node1: int) -> np.ndarray:
    cfg = load_config()
    s = cfg.shaft
    length = s.n_elements * s.element_length
    w_shaft = s.density * math.pi * s.diameter**2 / 4 * length * G_ACC
    loads = [(w_shaft, length / 2), (cfg.disk1.mass * G_ACC, (node1 - 1) * s.element_length),
             (cfg.disk2.mass * G_ACC, (cfg.disk2.node - 1) * s.element_length)]
    za, zb = [(n - 1) * s.element_length for n in cfg.bearing.nodes]
    r_b = sum(w * (z - za) for w, z in loads) / (zb - za)
    return np.array([sum(w for w, _ in loads) - r_b, r_b])


@pytest.mark.parametrize("node1", sorted(REACTIONS))
def test_static_bearing_reactions(node1: int) -> None:
    model = build_model(load_config(overrides=[f"disk1.node={node1}"]))
    r = model.static_bearing_loads()
    np.testing.assert_allclose(r, REACTIONS[node1], rtol=0, atol=1e-3)
    np.testing.assert_allclose(r, hand_reactions(node1), rtol=1e-12)


def test_total_weight_and_mass() -> None:
    cfg = load_config()
    model = build_model(cfg)
    w = -model.f_gravity[Y::5].sum()
    np.testing.assert_allclose(w, 54.556, atol=1e-3)
    np.testing.assert_allclose(model.static_bearing_loads().sum(), w, rtol=1e-13)
    s = cfg.shaft
    m_shaft = s.density * math.pi * s.diameter**2 / 4 * s.n_elements * s.element_length
    np.testing.assert_allclose(m_shaft, 1.7263, atol=1e-4)
    np.testing.assert_allclose(model.total_mass(), m_shaft + cfg.disk1.mass + cfg.disk2.mass, rtol=1e-13)
    # Gravity acts along −y only: no x force, and the lateral load equals −g × the y-translational mass.
    assert np.abs(model.f_gravity[0::5]).max() == 0.0


def unit_load_deflection(zc: float, z1: float) -> float:
    """Upward deflection (m) at zc of the rigidly supported Timoshenko beam under gravity (virtual work)."""
    cfg = load_config()
    s = cfg.shaft
    length = s.n_elements * s.element_length
    area = math.pi * s.diameter**2 / 4
    ei = s.youngs_modulus * math.pi * s.diameter**4 / 64
    kga = shear_coefficient(s.poisson, s.shear_formula) * s.youngs_modulus / (2 * (1 + s.poisson)) * area
    q = s.density * area * G_ACC
    za, zb = [(n - 1) * s.element_length for n in cfg.bearing.nodes]
    z2 = (cfg.disk2.node - 1) * s.element_length
    point = [(-cfg.disk1.mass * G_ACC, z1), (-cfg.disk2.mass * G_ACC, z2)]  # upward forces
    # Reactions of the real load (upward).
    moment_a = -q * length * (length / 2 - za) + sum(f * (z - za) for f, z in point)
    rb = -moment_a / (zb - za)
    ra = q * length - sum(f for f, _ in point) - rb
    forces = [(ra, za), (rb, zb)] + point
    # Unit upward load at zc.
    ub = -(zc - za) / (zb - za)
    unit = [(-1.0 - ub, za), (ub, zb), (1.0, zc)]

    def shear(z: float, conc: list[tuple[float, float]], dist: float) -> float:
        return dist * z + sum(f for f, zf in conc if zf <= z)

    def moment(z: float, conc: list[tuple[float, float]], dist: float) -> float:
        return dist * z * z / 2 + sum(f * (z - zf) for f, zf in conc if zf <= z)

    def integrand(z: float) -> float:
        return (moment(z, forces, -q) * moment(z, unit, 0.0) / ei
                + shear(z, forces, -q) * shear(z, unit, 0.0) / kga)

    # Between load points the integrand is a cubic polynomial: 3-point Gauss–Legendre is exact there.
    xg, wg = np.polynomial.legendre.leggauss(3)
    edges = sorted({0.0, za, zb, z1, z2, zc, length})
    total = 0.0
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        half = (hi - lo) / 2
        total += half * sum(w * integrand(lo + half * (x + 1)) for x, w in zip(xg, wg, strict=True))
    return total


@pytest.mark.parametrize("node1", [8, 5, 11])
def test_sag_rigid_supports_vs_unit_load(node1: int) -> None:
    model = build_model(load_config(overrides=RIGID + [f"disk1.node={node1}"]))
    q = linear.static_deflection(model, 0.0)
    za, zb = (model.z[n - 1] for n in model.bearing_nodes)
    ya, yb = (q[dof(n, Y)] for n in model.bearing_nodes)
    # The 1e9 springs compress by W/k (≈ 0.02–0.04 µm); measure relative to the chord through the journals.
    np.testing.assert_allclose([ya, yb], -model.static_bearing_loads() / 1e9, rtol=1e-6)
    for node in (node1, 14, 15, 1):
        z = model.z[node - 1]
        rel = q[dof(node, Y)] - (ya + (yb - ya) * (z - za) / (zb - za))
        ref = unit_load_deflection(z, model.z[node1 - 1])
        np.testing.assert_allclose(rel, ref, rtol=1e-10, atol=1e-16)  # measured: 5e-13


def test_sag_model_reference_values() -> None:
    """MODEL.md §15.2: Disk 1 57.2 µm down, Disk 2 14.1 µm up (the overhang rises)."""
    model = build_model(load_config(overrides=RIGID))
    q = linear.static_deflection(model, 0.0)
    np.testing.assert_allclose(q[dof(8, Y)] * 1e6, -57.2, atol=0.05)
    np.testing.assert_allclose(q[dof(14, Y)] * 1e6, 14.1, atol=0.05)
    # Lateral statics only: gravity moves nothing in x and no torsion.
    assert np.abs(q[0::5]).max() < 1e-18
    assert np.abs(q[4::5]).max() == 0.0
