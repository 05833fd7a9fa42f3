"""Craig–Bampton reduced model against the full 60-DOF lateral model.

Independent references:
* The full FE model, either as `reduce_model(cutoff_hz=inf)` (every interior mode kept: T is square and
  invertible, so it is the full lateral model in other coordinates) for time integration, or solved
  directly (`linear.static_deflection`, a symmetric eigen-solve of the full matrices) for statics and modes.
* MODEL.md §11.2: with rubbing at 5200 rpm (δ = 0.30 mm, 30 revolutions) the 16-DOF model matches the full
  one to ~1e-5 of the orbit size; here ≤ 1e-4 is required (measured 2.1e-5).
* Craig–Bampton theory: statics is exact for loads on the boundary DOFs (the constraint modes are the exact
  static response to boundary displacements); loads on interior DOFs (gravity) are exact only with every
  interior mode kept. Reduced frequencies are Rayleigh–Ritz upper bounds of the full ones.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from rotor_rig import linear
from rotor_rig.config import load_config
from rotor_rig.fe.assembly import X, Y, dof
from rotor_rig.model import build_model
from rotor_rig.reduced_model import reduce_model
from rotor_rig.solver.simulator import Simulator
from rotor_rig.speed import SpeedProfile


def test_rubbing_orbit_reduced_vs_full() -> None:
    model = build_model(load_config(overrides=["rub.clearance=0.30e-3"]))
    rpm = 5200.0
    xs = {}
    for cut in (None, np.inf):
        red = reduce_model(model, cutoff_hz=cut)
        assert red.n_lateral == (16 if cut is None else 60)
        sim = Simulator(red, SpeedProfile.constant(rpm), rtol=1e-5, steps_per_rev_min=256)
        ch = sim.advance(30 * 60.0 / rpm)
        assert sim.contact(ch).in_contact.any()  # the case does rub
        xs[cut], _ = sim.node_xy(ch, 14)
    size = np.ptp(xs[np.inf])
    err = np.abs(xs[None] - xs[np.inf]).max() / size
    assert err <= 1e-4, err
    assert err > 0.0  # the 16-DOF model is a genuine approximation


@pytest.mark.parametrize(("overrides", "rpm"), [([], 5200.0), (["bearing.model=linear"], 0.0)])
def test_gravity_statics(overrides: list[str], rpm: float) -> None:
    """Full model: exact. 2-kHz model: boundary DOFs exact, the rest to the interior-mode truncation."""
    model = build_model(load_config(overrides=overrides))
    lat = model.lateral
    q_full = linear.static_deflection(model, rpm)
    trans = [dof(n, k) for n in range(1, model.n_nodes + 1) for k in (X, Y)]
    boundary = [dof(n, k) for n in (*model.bearing_nodes, model.rub_node) for k in (X, Y)]
    errs = {}
    for cut in (np.inf, 2000.0, 500.0):
        red = reduce_model(model, cutoff_hz=cut)
        sim = Simulator(red, SpeedProfile.constant(rpm))
        q = red.T @ sim.static_reduced_state(rpm)
        errs[cut] = np.abs(q[trans] - q_full[trans]).max() / np.abs(q_full[trans]).max()
        if cut == np.inf:
            np.testing.assert_allclose(q[lat], q_full[lat], rtol=0, atol=1e-12 * np.abs(q_full).max())
        else:
            np.testing.assert_allclose(q[boundary], q_full[boundary], rtol=1e-9, atol=1e-16)
            # Disk 1 sag: measured 2.3e-6 (2 kHz) and 2.0e-4 (500 Hz) relative.
            np.testing.assert_allclose(q[dof(8, Y)], q_full[dof(8, Y)], rtol=1e-5 if cut == 2000.0 else 1e-3)
    # Measured: 4e-4 (capone) / 6e-4 (linear) at 2 kHz, largest at the free shaft ends (nodes 1, 15).
    assert errs[np.inf] < 1e-12 < errs[2000.0] < 1e-3
    assert errs[2000.0] < errs[500.0]


def test_boundary_load_statics_exact() -> None:
    """A static force at the rub node (a boundary DOF) is reproduced exactly by the 2-kHz model."""
    cfg = load_config(overrides=["bearing.model=linear"])
    model = build_model(cfg)
    k = cfg.bearing.linear_stiffness
    lat = model.lateral
    f = np.zeros(model.n_dof)
    f[dof(14, X)], f[dof(14, Y)] = 3.0, -7.0
    Kf = model.K.copy()
    for n in model.bearing_nodes:
        for c in (X, Y):
            Kf[dof(n, c), dof(n, c)] += k
    q_full = np.zeros(model.n_dof)
    q_full[lat] = np.linalg.solve(Kf[np.ix_(lat, lat)], f[lat])
    red = reduce_model(model)
    nl = red.n_lateral
    Kr = red.K[:nl, :nl].copy()
    for j in range(4):
        Kr[red.bidx[j], red.bidx[j]] += k
    eta = np.linalg.solve(Kr, (red.T.T @ f)[:nl])
    q = red.T[:, :nl] @ eta
    np.testing.assert_allclose(q[lat], q_full[lat], rtol=0, atol=1e-11 * np.abs(q_full).max())


def test_reduced_frequencies_on_linear_supports() -> None:
    """0 rpm, 5e6 N/m supports assembled on the boundary coordinates: < 1e-4 below 500 Hz, upper bounds."""
    cfg = load_config(overrides=["bearing.model=linear"])
    model = build_model(cfg)
    k = cfg.bearing.linear_stiffness
    lat = model.lateral
    Kf = model.K.copy()
    for n in model.bearing_nodes:
        for c in (X, Y):
            Kf[dof(n, c), dof(n, c)] += k
    w2 = sla.eigh(Kf[np.ix_(lat, lat)], model.M[np.ix_(lat, lat)], eigvals_only=True)
    f_full = np.sqrt(w2) / (2 * np.pi)
    red = reduce_model(model)
    nl = red.n_lateral
    Kr = red.K[:nl, :nl].copy()
    for j in range(4):
        Kr[red.bidx[j], red.bidx[j]] += k
    f_red = np.sqrt(sla.eigh(Kr, red.M[:nl, :nl], eigvals_only=True)) / (2 * np.pi)
    low = f_full < 500.0
    assert low.sum() == 6  # 59.6, 178.5, 301.8 Hz pairs
    rel = f_red[: low.sum()] / f_full[low] - 1.0
    assert np.all(rel > -1e-12)  # Rayleigh–Ritz: never below the full model
    assert np.all(rel < 1e-4), rel  # measured 1.7e-7, 1.9e-5, 5.2e-5
    # The fixed-interface modes kept are those of MODEL.md §11.2.
    np.testing.assert_allclose(red.lateral_mode_hz, np.repeat([92.3, 361.5, 773.2, 1061.0, 1400.8], 2),
                               rtol=5e-4)
