"""Natural frequencies, whirl directions, critical speeds and the linear whirl threshold of the rotor.

Independent references:
* MODEL.md §15.3 (0-rpm lateral frequencies on 1e9 and 5e6 N/m supports, Euler–Bernoulli rigid list),
  §3.2 (κ sensitivity), §6.4 (torsion 73.2 / 195.8 Hz ideal drive, 63.2 / 194.2 Hz coupling), §15.4
  (critical speeds against the Disk-1 node, and the oil-film unbalance peak) and §9.6 (linear stability
  threshold ≈ 5900 rpm, mode at 48 Hz): numbers of a separate numpy prototype.
* A symmetric generalized eigen-solve (scipy eigh) of matrices assembled here from the element level, with
  the supports added by hand, instead of `rotor_rig.linear.modes`' state-space solve.
* A two-inertia torsion model built from GJ/ℓ and the disk polar inertias (hand formula, 0.2 % here).
* Gyroscopic physics: forward whirl frequencies rise with speed and backward ones fall (MODEL.md §3.5).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from rotor_rig import linear
from rotor_rig.config import load_config
from rotor_rig.fe.assembly import X, Y, add_disk, assemble_shaft, dof, lateral_dofs
from rotor_rig.fe.shaft import shear_coefficient
from rotor_rig.model import build_model

RIGID_F = [60.645, 243.595, 387.36, 772.97, 1226.06, 1552.73, 2052.6, 3351.8]
SOFT_F = [59.584, 178.546, 301.846, 553.59, 624.65, 867.48, 1235.6, 2063.3]
EB_RIGID_F = [60.718, 244.27, 389.48, 780.24, 1250.8]
CRITICAL = {7: (3723, 3647), 8: (3719, 3648), 9: (3937, 3855)}  # MODEL.md §15.4 rigid, 5e6


def linear_support(k: float, *extra: str) -> list[str]:
    return ["bearing.model=linear", f"bearing.linear_stiffness={k}", "bearing.linear_damping=0",
            "damping.rayleigh_a=0", "damping.rayleigh_b=0", *extra]


def lateral_pairs(model, speed_rpm: float = 0.0, max_hz: float = 4000.0) -> np.ndarray:
    """Undamped lateral frequencies from `linear.modes`, one per x/y pair (0 rpm: degenerate pairs)."""
    ms = linear.modes(model, speed_rpm, damped=False, max_frequency_hz=max_hz)
    f = np.array([m.frequency_hz for m in ms if m.whirl != "torsional"])
    assert len(f) % 2 == 0
    np.testing.assert_allclose(f[0::2], f[1::2], rtol=1e-9)
    return f[0::2]


def eigh_supported(kappa: float, k_support: float) -> np.ndarray:
    """Lateral 0-rpm frequencies (Hz, one per pair) of shaft + disks + springs assembled here."""
    cfg = load_config()
    s = cfg.shaft
    gs = s.youngs_modulus / (2 * (1 + s.poisson))
    M, K, G = assemble_shaft(s.n_elements, s.element_length, s.youngs_modulus, gs, s.density, s.diameter,
                             kappa)
    for d in (cfg.disk1, cfg.disk2):
        M, G = add_disk(M, G, d.node, d.mass, d.polar_inertia, d.diametral_inertia)
    K = K.copy()
    for n in cfg.bearing.nodes:
        for k in (X, Y):
            K[dof(n, k), dof(n, k)] += k_support
    lat = lateral_dofs(cfg.n_nodes)
    w2 = sla.eigh(K[np.ix_(lat, lat)], M[np.ix_(lat, lat)], eigvals_only=True)
    f = np.sqrt(w2) / (2 * np.pi)
    np.testing.assert_allclose(f[0::2], f[1::2], rtol=1e-9)
    return f[0::2]


@pytest.mark.parametrize(("k", "ref"), [(1e9, RIGID_F), (5e6, SOFT_F)])
def test_zero_speed_frequencies(k: float, ref: list[float]) -> None:
    model = build_model(load_config(overrides=linear_support(k)))
    f = lateral_pairs(model)
    np.testing.assert_allclose(f[: len(ref)], ref, rtol=5e-5)
    np.testing.assert_allclose(f[: len(ref)], eigh_supported(shear_coefficient(0.3, "cowper"), k)[: len(ref)],
                               rtol=1e-9)


def test_shear_coefficient_sensitivity() -> None:
    """MODEL.md §3.2: first five rigid-support frequencies for κ = 0.7117 / 0.8864 / 0.9252."""
    ref = {"paper": [60.627, 243.43, 386.85, 771.2, 1220.1],
           "cowper": [60.645, 243.60, 387.36, 773.0, 1226.1],
           "hutchinson": [60.648, 243.62, 387.45, 773.3, 1227.1]}
    for formula, r in ref.items():
        model = build_model(load_config(overrides=linear_support(1e9, f"shaft.shear_formula={formula}")))
        np.testing.assert_allclose(lateral_pairs(model)[:5], r, rtol=1.5e-4, err_msg=formula)


def test_euler_bernoulli_rigid() -> None:
    """κ → ∞ (no config switch: assembled here at element level), MODEL.md §15.3."""
    f = eigh_supported(np.inf, 1e9)
    np.testing.assert_allclose(f[:5], EB_RIGID_F, rtol=5e-5)
    # The Timoshenko effect: 0.1 % on mode 1, ~2 % on mode 5.
    t = np.array(RIGID_F[:5])
    np.testing.assert_allclose(f[:5] / t - 1, [1.2e-3, 2.8e-3, 5.5e-3, 9.4e-3, 2.0e-2], rtol=0.1)


def two_inertia_torsion(coupling: float | None) -> np.ndarray:
    """Two-DOF estimate: disk polar inertias on massless shaft springs GJ/ℓ (ideal clamp or coupling)."""
    cfg = load_config()
    s = cfg.shaft
    gj = s.youngs_modulus / (2 * (1 + s.poisson)) * math.pi * s.diameter**4 / 32
    z1, z2 = (cfg.disk1.node - 1) * s.element_length, (cfg.disk2.node - 1) * s.element_length
    k1 = gj / z1 if coupling is None else 1.0 / (z1 / gj + 1.0 / coupling)
    k2 = gj / (z2 - z1)
    K = np.array([[k1 + k2, -k2], [-k2, k2]])
    M = np.diag([cfg.disk1.polar_inertia, cfg.disk2.polar_inertia])
    return np.sqrt(sla.eigh(K, M, eigvals_only=True)) / (2 * np.pi)


@pytest.mark.parametrize(("drive", "ref", "third"), [("ideal", (73.2, 195.8), 4634.0),
                                                      ("coupling", (63.2, 194.2), 3557.0)])
def test_torsional_frequencies(drive: str, ref: tuple[float, float], third: float) -> None:
    model = build_model(load_config(overrides=["bearing.model=linear", f"torsion.drive={drive}"]))
    f = [m.frequency_hz for m in linear.modes(model, 0.0, damped=False, max_frequency_hz=6000)
         if m.whirl == "torsional"]
    np.testing.assert_allclose(f[:2], ref, atol=0.05)
    np.testing.assert_allclose(f[2], third, rtol=5e-4)
    est = two_inertia_torsion(None if drive == "ideal" else model.config.torsion.coupling_stiffness)
    np.testing.assert_allclose(f[:2], est, rtol=5e-3)  # measured 0.2 %
    assert np.all(np.array(f[:2]) < est)  # shaft inertia only lowers them


def test_whirl_directions_rigid_supports() -> None:
    """At 5000 rpm each 0-rpm pair splits: the forward member rises, the backward member falls."""
    model = build_model(load_config(overrides=linear_support(1e9)))
    f0 = lateral_pairs(model)[:6]
    ms = [m for m in linear.modes(model, 5000.0, damped=False, max_frequency_hz=2500)
          if m.whirl != "torsional"]
    assert len(ms) >= 12
    for i, f in enumerate(f0):
        b, fw = ms[2 * i], ms[2 * i + 1]
        assert b.whirl == "backward" and fw.whirl == "forward", (i, b, fw)
        assert b.frequency_hz < f < fw.frequency_hz
    # The first pair (mostly Disk-1 translation, little tilt) splits by only 3.7 Hz at 5000 rpm.
    assert 1.0 < ms[1].frequency_hz - ms[0].frequency_hz < 10.0


def first_forward_crossing(node1: int, k: float) -> float:
    model = build_model(load_config(overrides=linear_support(k, f"disk1.node={node1}")))
    cs = linear.critical_speeds(model, (3000.0, 4500.0), damped=False, n_grid=16)
    assert cs, "no 1X crossing found"
    return cs[0]["speed_rpm"]


@pytest.mark.parametrize("node1", sorted(CRITICAL))
def test_critical_speeds(node1: int) -> None:
    for k, ref in zip((1e9, 5e6), CRITICAL[node1], strict=True):
        assert abs(first_forward_crossing(node1, k) - ref) < 5.0, (node1, k)


def test_critical_speed_is_a_campbell_crossing() -> None:
    """At the returned speed, the first forward mode of an independent state-space solve sits on 1X."""
    model = build_model(load_config(overrides=linear_support(1e9)))
    s = first_forward_crossing(8, 1e9)
    w = s * 2 * np.pi / 60
    lat = model.lateral
    ix = np.ix_(lat, lat)
    K = model.K[ix].copy()
    for n in model.bearing_nodes:
        for kk in (X, Y):
            i = int(np.where(lat == dof(n, kk))[0][0])
            K[i, i] += 1e9
    n = len(lat)
    Minv = np.linalg.inv(model.M[ix])
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -w * Minv @ model.G[ix]]])
    f = np.sort(np.abs(np.linalg.eigvals(A).imag)) / (2 * np.pi)
    f = f[0::2]  # conjugate pairs
    # Modes 1 (backward) and 2 (forward) of the split first pair; the forward one equals s/60.
    assert abs(f[1] - s / 60.0) < 0.01


def test_oil_film_unbalance_peak() -> None:
    """MODEL.md §15.4: linearised oil film, Rayleigh 1 %, 10-rpm grid: Disk 1 peaks at 3520 rpm."""
    model = build_model(load_config())
    speeds = np.arange(2000.0, 6000.0 + 1, 10.0)
    r = linear.unbalance_response(model, speeds, [8, 14])
    assert abs(speeds[r[:, 0].argmax()] - 3520.0) <= 20.0
    # Disk 2: a broad, flat maximum near 5660 rpm (indicative only).
    assert abs(speeds[r[:, 1].argmax()] - 5660.0) <= 50.0


def least_damped(model, rpm: float) -> linear.Mode:
    """The least-damped lateral mode below 100 Hz."""
    ms = [m for m in linear.modes(model, rpm, max_frequency_hz=100.0) if m.whirl != "torsional"]
    return min(ms, key=lambda m: m.damping_ratio)


def test_linear_whirl_threshold() -> None:
    """MODEL.md §9.6: with the linearised oil film the 48-Hz forward mode goes unstable near 5900 rpm."""
    model = build_model(load_config())
    lo, hi = least_damped(model, 5600.0), least_damped(model, 6200.0)
    assert lo.damping_ratio > 0.0 > hi.damping_ratio
    for m in (lo, hi):
        assert m.whirl == "forward"
        assert 47.0 < m.frequency_hz < 49.5
    a, b = 5600.0, 6200.0
    while b - a > 5.0:
        c = 0.5 * (a + b)
        a, b = (c, b) if least_damped(model, c).damping_ratio > 0 else (a, c)
    threshold = 0.5 * (a + b)
    assert abs(threshold - 5900.0) < 100.0
    ratio = least_damped(model, threshold).frequency_hz / (threshold / 60.0)
    assert 0.46 < ratio < 0.50  # ≈ 0.48X at onset
