"""Failure modes of the Simulator: divergence is an exception carrying a finite state, never NaN output;
invalid start conditions are configuration errors.

Independent references: the physics of the cases. With the film-force guard set below the static
eccentricity (eps_max = 0.5 < ε0 = 0.57 at bearing 13, MODEL.md §9.4) and no bushing, or with a film
~2000× too thin (μ = 1e-5 Pa s), the film cannot carry the weight and the journal must leave the clearance;
the run must stop with `DivergenceError` once ε exceeds solver.divergence_eps (1.2). With the nominal film
and bushing, even an absurd unbalance (e = 50 mm at 11000 rpm) is held near the wall (ε ≈ 1.01, finite).
The oil film needs speed (MODEL.md §9.5): starting below solver.min_speed_rpm is a `ConfigError`.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from rotor_rig.config import load_config, validate_speed_rpm
from rotor_rig.errors import ConfigError, DivergenceError, RotorRigError
from rotor_rig.model import build_model
from rotor_rig.reduced_model import reduce_model
from rotor_rig.solver.simulator import Simulator
from rotor_rig.speed import RPM, SpeedProfile


def make(overrides: list[str], rpm: float) -> Simulator:
    return Simulator(reduce_model(build_model(load_config(overrides=overrides))), SpeedProfile.constant(rpm))


def run_until_divergence(sim: Simulator, chunk_s: float = 0.005, n_max: int = 200):
    chunks = []
    with pytest.raises(DivergenceError) as info:
        for _ in range(n_max):
            chunks.append(sim.advance(chunk_s))
    return info.value, chunks


@pytest.mark.parametrize(("overrides", "t_min"), [
    (["bearing.eps_max=0.5", "bearing.bushing=false"], 0.0),
    (["bearing.viscosity=1e-5", "bearing.bushing=false"], 0.05),
])
def test_divergence_error(overrides: list[str], t_min: float) -> None:
    sim = make(overrides, 5200.0)
    err, chunks = run_until_divergence(sim)
    assert isinstance(err, RotorRigError) and isinstance(err, FloatingPointError)
    assert np.isfinite(err.t_s) and t_min <= err.t_s < 1.0
    assert "eccentricity" in err.reason and "1.2" in err.reason
    assert str(err).startswith("simulation diverged at t =")
    assert err.state.shape == (2 * sim.reduced.n_lateral,)
    assert np.all(np.isfinite(err.state))
    # The state is where the journal left the film: beyond divergence_eps, but not absurdly far.
    b = sim.reduced.bidx
    clearance = sim.reduced.model.config.bearing.clearance
    ecc = max(np.hypot(err.state[b[0]], err.state[b[1]]), np.hypot(err.state[b[2]], err.state[b[3]]))
    assert 1.2 < ecc / clearance < 2.0
    assert sim.max_eccentricity_ratio > 1.2
    # Everything returned before is finite and inside the limit.
    assert len(chunks) >= (1 if t_min > 0 else 0)
    for c in chunks:
        assert np.all(np.isfinite(c.q)) and np.all(np.isfinite(c.v))
        assert sim.eccentricity_ratios(c).max() <= 1.2
    if chunks:
        assert chunks[-1].t_s[-1] <= err.t_s
    # A diverged simulator stays diverged: the next call raises again rather than returning output.
    with pytest.raises(DivergenceError):
        sim.advance(0.001)


def test_restore_before_divergence_reproduces_it() -> None:
    sim = make(["bearing.viscosity=1e-5", "bearing.bushing=false"], 5200.0)
    snap = sim.snapshot()
    first, _ = run_until_divergence(sim)
    sim.restore(snap)
    second, _ = run_until_divergence(sim)
    assert first.t_s == second.t_s
    np.testing.assert_array_equal(first.state, second.state)


def test_absurd_unbalance_stays_finite() -> None:
    """e = 50 mm at 11000 rpm (≈ 1.6e5 N on Disk 1): the film and bushing hold the journal; output finite."""
    sim = make(["disk1.eccentricity=0.05", "disk2.eccentricity=0.05"], 11000.0)
    for _ in range(10):
        ch = sim.advance(0.01)
        assert np.all(np.isfinite(ch.q)) and np.all(np.isfinite(ch.v))
    assert 0.98 < sim.max_eccentricity_ratio < 1.2


@pytest.mark.parametrize("rpm", [0.0, 50.0, 99.0])
def test_start_below_min_speed_capone(rpm: float) -> None:
    red = reduce_model(build_model(load_config()))
    assert red.model.config.solver.min_speed_rpm == 100.0
    with pytest.raises(ConfigError) as info:
        Simulator(red, SpeedProfile.constant(rpm))
    assert "min_speed_rpm" in str(info.value)
    # A ramp that starts too slowly is rejected too, even if it reaches a valid speed later.
    with pytest.raises(ConfigError):
        Simulator(red, SpeedProfile.from_knots([0.0, 1.0], [rpm * RPM, 1000.0 * RPM]))
    # The minimum itself is accepted.
    Simulator(red, SpeedProfile.constant(100.0))


def test_linear_bearings_allow_zero_speed() -> None:
    sim = make(["bearing.model=linear"], 0.0)
    ch = sim.advance(0.01)
    assert np.all(np.isfinite(ch.q))


def test_speed_above_max_rejected() -> None:
    red = reduce_model(build_model(load_config()))
    with pytest.raises(ConfigError) as info:
        Simulator(red, SpeedProfile.parse("hold:5000:0.1,ramp:12500:1000"))
    assert "max_speed_rpm" in str(info.value)


def test_max_speed_itself_is_accepted() -> None:
    """validate_speed_rpm accepts solver.max_speed_rpm; the Simulator must accept the same speed."""
    cfg = load_config()
    red = reduce_model(build_model(cfg))
    top = cfg.solver.max_speed_rpm
    assert validate_speed_rpm(top, cfg) == top
    Simulator(red, SpeedProfile.constant(top))


def test_collapsed_step_is_a_divergence_with_its_time() -> None:
    """Issue 10 item 12: a contact far too stiff for its clearance (k_r = 1e12 N/m^1.5 against a 1-µm gap at
    5200 rpm) made the solver crawl at ~2e-7 s steps, 5e4 per revolution, with no output for minutes. The
    step-collapse check (a mean step below min(1e-6 s, T_rev / 20000) over 1000 steps or more, looked at
    after every 10 ms of simulated time) stops it at once."""
    sim = make(["rub.clearance=1e-6", "rub.stiffness=1e12"], 5200.0)
    t0 = time.perf_counter()
    err, chunks = run_until_divergence(sim, chunk_s=0.01, n_max=20)
    assert time.perf_counter() - t0 < 20.0  # the crawl takes minutes; detected after one piece (~1 s)
    assert "step size collapsed" in err.reason and "steps per revolution" in err.reason
    assert 0.0 < err.t_s <= 0.011 and np.all(np.isfinite(err.state))
    with pytest.raises(DivergenceError):  # and it stays diverged
        sim.advance(0.001)
    assert str(err).startswith("simulation diverged at t =")


def test_stiff_but_valid_contact_runs() -> None:
    """The same contact at 3000 rpm, friction off, rests on the stator (a 1.4-µm orbit): steps stay large,
    so the collapse check must not fire on it."""
    sim = make(["rub.clearance=1e-6", "rub.stiffness=1e12", "rub.friction=0"], 3000.0)
    ch = sim.advance(0.15)
    assert np.all(np.isfinite(ch.q)) and sim.stats.steps < 5000


def test_sample_rate_is_bounded_above_only() -> None:
    """The top of solver.probe_rate_hz's range bounds the Simulator's buffers (1e9 Hz asked for 26.8 GiB);
    low rates stay allowed: a sweep samples 64 times per revolution, 50 Hz at 47 rpm on linear bearings."""
    red = reduce_model(build_model(load_config(overrides=["bearing.model=linear"])))
    with pytest.raises(ConfigError) as info:
        Simulator(red, SpeedProfile.constant(3000.0), fs_hz=1e9)
    assert info.value.key == "fs_hz" and "(0, 1e+06] (Hz)" in str(info.value)
    ch = Simulator(red, SpeedProfile.constant(47.0), fs_hz=50.0).advance(0.1)
    assert len(ch.t_s) == 5
