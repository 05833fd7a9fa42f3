"""`Simulator.set_parameters`: force parameters changed during a run, and one reduced model for many.

A change scheduled before the run and the same change requested live (at a chunk boundary, before the
integrator reaches its instant) must give bit-identical runs: the new laws act from the end of the first
step that reaches the instant, and steps do not depend on chunk ends. A `Simulator` on the base
configuration's reduced model with another value's `ForceParameters` must run bit for bit as one on
that value's own rebuilt and re-reduced model (the sweep's shared model, `rotor_rig.sweeps`).
"""

from __future__ import annotations

import numpy as np
import pytest

from rotor_rig.config import load_config
from rotor_rig.forces.parameters import ForceParameters
from rotor_rig.model import build_model
from rotor_rig.reduced_model import reduce_model
from rotor_rig.solver.simulator import Simulator
from rotor_rig.speed import RPM, SpeedProfile

FIELDS = ("t_s", "q", "v", "speed_rad_s", "phase_rad", "keyphasor_t_s", "keyphasor_q")
T_CHANGE_S = 0.12
FS_HZ = 5120.0


@pytest.fixture(scope="module")
def cfg():
    return load_config()


@pytest.fixture(scope="module")
def reduced(cfg):
    return reduce_model(build_model(cfg))


@pytest.fixture(scope="module")
def changed(cfg) -> ForceParameters:
    """More unbalance and a rub clearance the orbit reaches."""
    return ForceParameters.from_config(cfg.with_overrides({"disk1.eccentricity": 1.5 * cfg.disk1.eccentricity,
                                                           "disk2.eccentricity": 1.5 * cfg.disk2.eccentricity,
                                                           "rub.clearance": 0.3 * cfg.rub.clearance}))


def profile() -> SpeedProfile:
    return SpeedProfile.from_knots([0.0], [4000.0 * RPM])


def joined(chunks) -> dict[str, np.ndarray]:
    return {f: np.concatenate([getattr(c, f) for c in chunks]) for f in FIELDS}


def test_changes_apply_in_time_order_and_a_later_call_replaces_an_instant(cfg, reduced, changed):
    """Changes given out of order, one instant given twice (the later call wins), run as the same changes
    given once each in order; the ground-truth rub state follows the parameters of each span."""
    tighter = ForceParameters.from_config(cfg.with_overrides({"rub.clearance": 0.25 * cfg.rub.clearance}))
    base = ForceParameters.from_config(cfg)
    ordered = Simulator(reduced, profile(), fs_hz=FS_HZ)
    for at, params in ((0.05, changed), (0.1, tighter), (0.15, base)):
        ordered.set_parameters(params, at_s=at)
    shuffled = Simulator(reduced, profile(), fs_hz=FS_HZ)
    for at, params in ((0.15, base), (0.05, tighter), (0.1, tighter), (0.05, changed)):
        shuffled.set_parameters(params, at_s=at)
    a, b = ordered.advance_samples(1024), shuffled.advance_samples(1024)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(b, f), getattr(a, f), err_msg=f)
    for f in ("in_contact", "normal_force_n", "penetration_m", "friction_torque_nm"):
        np.testing.assert_array_equal(getattr(shuffled.contact(b), f), getattr(ordered.contact(a), f))
    # The spans carry each change: a run that never changed has another contact history.
    plain = Simulator(reduced, profile(), fs_hz=FS_HZ)
    assert not np.array_equal(plain.contact(plain.advance_samples(1024)).penetration_m,
                              ordered.contact(a).penetration_m)


def test_scheduled_change_equals_live_change(reduced, changed):
    ahead = Simulator(reduced, profile(), fs_hz=FS_HZ)
    ahead.set_parameters(changed, at_s=T_CHANGE_S)
    one_go = joined([ahead.advance_samples(1536)])

    live = Simulator(reduced, profile(), fs_hz=FS_HZ)
    chunks = [live.advance_samples(256)]
    assert live.integrator_t_s < T_CHANGE_S
    live.set_parameters(changed, at_s=T_CHANGE_S)
    chunks += [live.advance_samples(64) for _ in range(20)]
    stepped = joined(chunks)
    for f in FIELDS:
        np.testing.assert_array_equal(stepped[f], one_go[f], err_msg=f)
    assert live.parameters is changed and ahead.parameters is changed

    # The change acts: the same run without it agrees before the instant, and not long after.
    plain = joined([Simulator(reduced, profile(), fs_hz=FS_HZ).advance_samples(1536)])
    before = one_go["t_s"] < T_CHANGE_S
    np.testing.assert_array_equal(one_go["q"][before], plain["q"][before])
    assert not np.allclose(one_go["q"][-100:], plain["q"][-100:], rtol=0, atol=1e-7)


def test_contact_uses_the_parameters_in_force(reduced, cfg):
    sim = Simulator(reduced, profile(), fs_hz=FS_HZ)
    sim.set_parameters(ForceParameters.from_config(cfg.with_overrides({"rub.enabled": False})),
                       at_s=T_CHANGE_S)
    chunk = sim.advance_samples(1536)
    rub = sim.contact(chunk)
    # The base configuration rubs at 4000 rpm; once the change has acted (within a step), nothing does.
    assert rub.in_contact[chunk.t_s < T_CHANGE_S].any()
    assert not rub.in_contact[chunk.t_s > T_CHANGE_S + 1e-3].any()


def test_change_in_the_past_or_on_other_nodes_is_refused(reduced, changed, cfg):
    sim = Simulator(reduced, profile(), fs_hz=FS_HZ)
    sim.advance(0.05)
    with pytest.raises(ValueError, match="earliest"):
        sim.set_parameters(changed, at_s=0.01)
    other = ForceParameters.from_config(cfg.with_overrides({"rub.node": cfg.rub.node - 1}))
    with pytest.raises(ValueError, match="nodes"):
        sim.set_parameters(other)


@pytest.mark.parametrize("overrides", [{"disk2.eccentricity": 2e-4, "disk1.eccentricity": 2e-4},
                                       {"rub.clearance": 1.5e-4},
                                       {"rub.stiffness": 5e7, "rub.clearance": 1.5e-4}])
def test_one_reduced_model_serves_a_sweep(cfg, reduced, overrides):
    vcfg = cfg.with_overrides(overrides)
    own = Simulator(reduce_model(build_model(vcfg)), profile(), fs_hz=FS_HZ).advance(0.1)
    shared = Simulator(reduced, profile(), fs_hz=FS_HZ, params=ForceParameters.from_config(vcfg)).advance(0.1)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(shared, f), getattr(own, f), err_msg=f)
