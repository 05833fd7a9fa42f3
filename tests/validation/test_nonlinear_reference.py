"""Nonlinear steady states of the nominal rotor against the prototype scan of MODEL.md §15.6 and §11.3.

Independent references (a separate numpy prototype, fixed-step RK4 on the same 16-DOF reduced model):
* maximum Disk-2 radius over 64 recorded revolutions after 200 transient revolutions at constant speed from
  the static equilibrium: 2000 rpm 0.094 mm, 3420 rpm 0.515 mm (rub), 5200 rpm 0.318 mm, each to 2 %;
  3750 rpm 1.8343 mm, the converged value of §11.3 (RK4 at 4 µs gives 1.857 mm), to 0.2 %;
* rubbing at 3420 and 3750 rpm only (δ = 0.45 mm), all P1 (§15.6, §12.5 period test on the keyphasor);
* e = 0.05 mm: P1 at 5500 rpm, P2 with a 0.5X line at 6000 rpm, sub-synchronous oil whirl 0.45–0.47X
  from 6500 rpm, never rubbing (§14 item 8, §15.6).
"""

from __future__ import annotations

import numpy as np
import pytest

from rotor_rig.config import load_config
from rotor_rig.fe.assembly import X
from rotor_rig.model import build_model
from rotor_rig.reduced_model import reduce_model
from rotor_rig.solver.simulator import Chunk, Simulator
from rotor_rig.speed import SpeedProfile

SMALL_E = ["disk1.eccentricity=0.05e-3", "disk2.eccentricity=0.05e-3"]


def steady(rpm: float, overrides: list[str] | tuple[str, ...] = (), n_rec: int = 64,
           n_tr: int = 200) -> tuple[Simulator, Chunk]:
    sim = Simulator(reduce_model(build_model(load_config(overrides=list(overrides)))),
                    SpeedProfile.constant(rpm))
    t_rev = 60.0 / rpm
    sim.advance(n_tr * t_rev)
    return sim, sim.advance(n_rec * t_rev)


def poincare_x(sim: Simulator, chunk: Chunk) -> np.ndarray:
    return chunk.keyphasor_q @ sim.reduced.physical(14, X)


def period(points: np.ndarray, size: float, tol: float = 1e-3, n_max: int = 16) -> int | None:
    """Smallest n with |P_{k+n} − P_k| < tol·size for all k (MODEL.md §12.5), or None."""
    for n in range(1, n_max + 1):
        if np.abs(points[n:] - points[:-n]).max() < tol * size:
            return n
    return None


def spectrum(x: np.ndarray, fs: float, rpm: float) -> tuple[np.ndarray, np.ndarray]:
    """Hann-windowed amplitude spectrum against the order f/f_rot."""
    w = np.hanning(len(x))
    amp = np.abs(np.fft.rfft((x - x.mean()) * w)) * 2 / w.sum()
    return np.fft.rfftfreq(len(x), 1 / fs) / (rpm / 60.0), amp


@pytest.mark.parametrize(("rpm", "r_ref", "rtol", "rub"), [
    (2000.0, 0.094e-3, 0.02, False),
    (3420.0, 0.515e-3, 0.02, True),
    (3750.0, 1.8343e-3, 0.002, True),
    (5200.0, 0.318e-3, 0.02, False),
])
def test_nominal_max_radius_and_rub(rpm: float, r_ref: float, rtol: float, rub: bool) -> None:
    sim, ch = steady(rpm)
    x, y = sim.node_xy(ch, 14)
    r = np.hypot(x, y)
    assert abs(r.max() / r_ref - 1.0) < rtol, r.max()
    contact = sim.contact(ch)
    assert bool(contact.in_contact.any()) is rub
    delta = sim.reduced.model.config.rub.clearance
    assert bool(r.max() > delta) is rub
    if rub:
        # Ground-truth contact agrees with the geometry sample by sample, and pushes inward.
        np.testing.assert_array_equal(contact.in_contact, r > delta)
        np.testing.assert_allclose(contact.penetration_m[r > delta], (r - delta)[r > delta], rtol=1e-9)
        assert np.all(contact.normal_force_n[contact.in_contact] > 0.0)
        assert np.all(contact.friction_torque_nm[contact.in_contact] < 0.0)  # opposes the spin
        # Note: the nominal orbit is nearly circular and centred, so at 3420 and 3750 rpm the model is in
        # full annular rub (contact 100 % of the time, r_min > δ), not the paper's "slight local rub".
    # P1 everywhere on the nominal scan.
    px = poincare_x(sim, ch)
    assert len(px) == 64
    assert period(px, max(np.ptp(x), np.ptp(y))) == 1
    # Journals run eccentric but inside the film (MODEL.md §15.6: ε_max 0.77–0.90; higher near the critical).
    assert 0.5 < sim.eccentricity_ratios(ch).max() < 0.97


@pytest.mark.parametrize(("rpm", "expect"), [(5500.0, 1), (6000.0, 2), (6500.0, None)])
def test_small_unbalance_oil_whirl(rpm: float, expect: int | None) -> None:
    sim, ch = steady(rpm, SMALL_E, n_rec=128)
    x, y = sim.node_xy(ch, 14)
    px = poincare_x(sim, ch)
    size = max(np.ptp(x), np.ptp(y), 1e-7)
    assert period(px, size) == expect
    assert not sim.contact(ch).in_contact.any()
    order, amp = spectrum(x, ch.fs_hz, rpm)
    one_x = amp[np.abs(order - 1.0) < 0.05].max()
    sub = (order > 0.3) & (order < 0.8)
    k = np.argmax(np.where(sub, amp, 0.0))
    if expect == 1:
        assert amp[sub].max() < 1e-3 * one_x  # only 1X (and harmonics)
    elif expect == 2:
        assert abs(order[k] - 0.5) < 0.01 and amp[k] > 0.1 * one_x
    else:
        # Oil whirl: a strong sub-synchronous line at 0.44–0.49X, not locked to 0.5X.
        assert 0.44 < order[k] < 0.49, order[k]
        assert amp[k] > 0.2 * one_x
        assert np.hypot(x, y).max() < 0.17e-3
