"""Energy conservation of the integrated reduced model in a conservative configuration.

Independent reference: mechanics. With linear springs on the journals (no damping), no Rayleigh damping, no
gravity, no unbalance and no rub, the reduced equations M q̈ + Ω G q̇ + (K + K_b) q = 0 have the invariant
E = ½ q̇ᵀ M q̇ + ½ qᵀ (K + K_b) q, at any constant speed (G is skew, so gyroscopic forces do no work).
K_b is assembled here from the support stiffness on the journal coordinates, not taken from the library.

Measured over 1 s (≈ 60 periods of the 59.6-Hz mode, 2 kHz-mode content included) from a displaced state:
relative energy loss 2.4e-8 (rtol 1e-6), 1.6e-9 (rtol 1e-7), 3.7e-2 at the default rtol 1e-2; at 3000 rpm
6.9e-8 (rtol 1e-6). The L-stable Rosenbrock methods only ever dissipate: energy never grows.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotor_rig.config import load_config
from rotor_rig.fe.assembly import X, Y, dof
from rotor_rig.model import build_model
from rotor_rig.reduced_model import reduce_model
from rotor_rig.solver.simulator import Simulator
from rotor_rig.speed import SpeedProfile

CONSERVATIVE = ["bearing.model=linear", "bearing.linear_damping=0", "damping.rayleigh_a=0",
                "damping.rayleigh_b=0", "gravity.g=0", "disk1.eccentricity=0", "disk2.eccentricity=0",
                "rub.enabled=false"]


@pytest.fixture(scope="module")
def system():
    cfg = load_config(overrides=CONSERVATIVE)
    model = build_model(cfg)
    red = reduce_model(model)
    nl = red.n_lateral
    K = red.K[:nl, :nl].copy()
    for j in range(4):  # x, y of both journals
        K[red.bidx[j], red.bidx[j]] += cfg.bearing.linear_stiffness
    M = red.M[:nl, :nl]
    # Initial state: the static shape under forces at Disk 1 and Disk 2 (all modes excited), plus a velocity
    # field of a different shape.
    f = np.zeros(model.n_dof)
    f[dof(8, X)], f[dof(8, Y)], f[dof(14, X)] = 100.0, -50.0, -30.0
    q0 = np.linalg.solve(K, (red.T.T @ f)[:nl])
    g = np.zeros(model.n_dof)
    g[dof(5, Y)], g[dof(14, Y)] = 40.0, 20.0
    v0 = 200.0 * np.linalg.solve(K, (red.T.T @ g)[:nl])
    return red, M, K, q0, v0


def energy(M: np.ndarray, K: np.ndarray, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    return 0.5 * np.einsum("ij,jk,ik->i", v, M, v) + 0.5 * np.einsum("ij,jk,ik->i", q, K, q)


def run(system, rpm: float, rtol: float, duration: float = 1.0) -> tuple[np.ndarray, float]:
    red, M, K, q0, v0 = system
    nl = red.n_lateral
    sim = Simulator(red, SpeedProfile.constant(rpm), rtol=rtol)
    sim.set_lateral_state(q0, v0)
    ch = sim.advance(duration)
    np.testing.assert_array_equal(ch.q[0, :nl], q0)  # the first sample is the state set
    e0 = energy(M, K, q0[None], v0[None])[0]
    return energy(M, K, ch.q[:, :nl], ch.v[:, :nl]) / e0 - 1.0, e0


def test_initial_state_is_mixed(system) -> None:
    red, M, K, q0, v0 = system
    kin, pot = 0.5 * v0 @ M @ v0, 0.5 * q0 @ K @ q0
    assert 1e-3 < kin / pot < 0.1


@pytest.mark.parametrize(("rpm", "rtol", "bound"),
                         [(0.0, 1e-6, 1e-6), (0.0, 1e-7, 1e-7), (3000.0, 1e-6, 1e-6)])
def test_energy_conserved_tight_tolerance(system, rpm: float, rtol: float, bound: float) -> None:
    rel, _ = run(system, rpm, rtol)
    assert np.abs(rel).max() < bound, np.abs(rel).max()
    assert rel.max() <= 1e-12  # never above the initial energy


def test_energy_error_shrinks_with_tolerance(system) -> None:
    loose, _ = run(system, 0.0, 1e-5, duration=0.5)
    tight, _ = run(system, 0.0, 1e-7, duration=0.5)
    assert np.abs(tight).max() < np.abs(loose).max() / 20.0


@pytest.mark.parametrize(("method", "kept"), [("rodas4", 0.95), ("rodas3", 0.0)])
def test_energy_never_grows_default_tolerance(system, method: str, kept: float) -> None:
    """At the default rtol the L-stable methods dissipate but never add energy.

    Samples come from the cubic Hermite interpolant between steps, which is not itself a step of the
    method, so a 1e-4 allowance covers interpolation wiggle (measured 4e-5 with RODAS3's long steps).
    Measured losses over 1 s at 0 rpm: RODAS4 2.6 %; RODAS3 all of it (to 1e-12 of E0): at 0 rpm the
    bound h ≤ T_rev/steps_per_rev_min does not act (T_rev is taken at 1 rad/s) and RODAS3's error estimate
    accepts ~2 steps per 60-Hz period, where |R(iωh)| ≈ 0.7 (see tests/solver/test_rosenbrock_order.py).
    """
    red, M, K, q0, v0 = system
    sim = Simulator(red, SpeedProfile.constant(0.0), method=method)
    assert sim.rtol == red.model.config.solver.rtol
    sim.set_lateral_state(q0, v0)
    ch = sim.advance(1.0)
    nl = red.n_lateral
    e = energy(M, K, ch.q[:, :nl], ch.v[:, :nl])
    e0 = e[0]
    assert e.max() <= e0 * (1 + 1e-4)
    assert e[-1] < e0
    assert e[-1] >= kept * e0
    # Coarse monotonicity: the energy maxima of successive 0.1-s windows do not increase.
    w = e[: len(e) // 10 * 10].reshape(10, -1).max(axis=1)
    assert np.all(np.diff(w) <= 1e-4 * e0)
