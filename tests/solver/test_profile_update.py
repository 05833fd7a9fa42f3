"""`Simulator.update_profile`: a live speed change is the same run as the profile known from the start.

Independent reference: one run under the complete profile (hold, then ramp). The other run starts at a
constant speed and, at a chunk boundary, swaps in that same complete profile, whose ramp starts after the
integrator's current step time. Kernel steps never cross a knot and depend only on the speed history, so
both runs must give bit-identical samples. A ramp starting exactly at the integrator's time agrees to the
size of the unbalance ramp term (see the docstring of update_profile). Both profiles share their top speed,
because the error scale is set from it at construction.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotor_rig.config import load_config
from rotor_rig.model import build_model
from rotor_rig.reduced_model import reduce_model
from rotor_rig.solver import kernel as kn
from rotor_rig.solver.simulator import Simulator
from rotor_rig.speed import RPM, SpeedProfile


@pytest.fixture(scope="module")
def reduced():
    return reduce_model(build_model(load_config()))


def coastdown_from(t_ramp: float) -> SpeedProfile:
    """4000 rpm until ``t_ramp`` (s), then down to 3000 rpm at 2000 rpm/s."""
    return SpeedProfile.from_knots([0.0, t_ramp, t_ramp + 0.5], np.array([4000.0, 4000.0, 3000.0]) * RPM)


def integrator_time(sim: Simulator) -> float:
    return float(sim.snapshot().step_control[kn.TS_T])


FIELDS = ("t_s", "q", "v", "speed_rad_s", "phase_rad", "keyphasor_t_s", "keyphasor_q")


def switched_and_one_go(reduced, delay_s: float):
    live = Simulator(reduced, SpeedProfile.constant(4000.0))
    first = live.advance(0.1)
    t_int = integrator_time(live)
    assert live.t_s - 1 / live.fs_hz <= t_int  # the integrator may be ahead of the last sample
    prof = coastdown_from(t_int + delay_s)
    live.update_profile(prof)
    second = live.advance(0.7)
    assert second.speed_rad_s[-1] == pytest.approx(3000.0 * RPM)  # the new profile did act
    return first, second, Simulator(reduced, prof).advance(0.8)


@pytest.mark.parametrize("delay_s", [1e-6, 0.0123])
def test_switch_equals_one_go(reduced, delay_s: float) -> None:
    first, second, one = switched_and_one_go(reduced, delay_s)
    for f in FIELDS:
        live = np.concatenate([getattr(first, f), getattr(second, f)])
        np.testing.assert_array_equal(live, getattr(one, f), err_msg=f)


def test_switch_exactly_at_integrator_time(reduced) -> None:
    # A knot exactly at the integrator's time is not bit-identical: a run that knows the knot evaluates the
    # last stage of the step ending on it with the ramp's Ω̇ (the unbalance ramp term), while the live run had
    # constant speed there. The difference is of the size of that term (Ω̇ / Ω² ~ 1e-3) over one step.
    first, second, one = switched_and_one_go(reduced, 0.0)
    live_q = np.concatenate([first.q, second.q])
    np.testing.assert_array_equal(np.concatenate([first.t_s, second.t_s]), one.t_s)
    np.testing.assert_array_equal(np.concatenate([first.phase_rad, second.phase_rad]), one.phase_rad)
    np.testing.assert_allclose(live_q, one.q, rtol=0, atol=1e-3 * np.abs(one.q).max())


def test_late_trajectory_at_earliest_change_equals_one_go(reduced) -> None:
    # A trajectory planned for 0.05 s arrives when the integrator is past 0.1 s: the simulator node splices
    # it in from `earliest_change_s`, the first sample instant after the integrator. That run is the one-go
    # run of the spliced profile, bit for bit, so a recording reproduces from its recorded applied time.
    live = Simulator(reduced, SpeedProfile.constant(4000.0))
    first = live.advance(0.1)
    t_apply = live.earliest_change_s
    assert integrator_time(live) < t_apply <= integrator_time(live) + 1 / live.fs_hz
    assert (t_apply * live.fs_hz).is_integer()
    prof = live.profile.spliced(t_apply, [0.05, 0.55], np.array([4000.0, 3000.0]) * RPM)
    live.update_profile(prof)
    second = live.advance(0.7)
    one = Simulator(reduced, prof).advance(0.8)
    for f in FIELDS:
        np.testing.assert_array_equal(np.concatenate([getattr(first, f), getattr(second, f)]),
                                      getattr(one, f), err_msg=f)


def test_discontinuous_profile_rejected(reduced) -> None:
    sim = Simulator(reduced, SpeedProfile.constant(4000.0))
    sim.advance(0.05)
    t_int = integrator_time(sim)
    old_state = sim.snapshot()
    # A speed step at the integrator's time.
    with pytest.raises(ValueError, match="speed"):
        sim.update_profile(SpeedProfile.constant(3000.0))
    # A ramp that started in the past the integrator has already used.
    with pytest.raises(ValueError, match="speed"):
        sim.update_profile(coastdown_from(t_int - 1e-3))
    # The right speed but a phase jump.
    with pytest.raises(ValueError, match="phase"):
        sim.update_profile(SpeedProfile.from_knots([0.0], [4000.0 * RPM], phase0=1.0))
    assert sim.profile.knots_t.tolist() == [0.0]
    np.testing.assert_array_equal(sim.snapshot().z, old_state.z)


def test_over_speed_rejected(reduced) -> None:
    from rotor_rig.errors import ConfigError

    sim = Simulator(reduced, SpeedProfile.constant(4000.0))
    sim.advance(0.01)
    t_int = integrator_time(sim)
    too_fast = SpeedProfile.from_knots([0.0, t_int, t_int + 1.0], np.array([4000.0, 4000.0, 1e6]) * RPM)
    with pytest.raises(ConfigError):
        sim.update_profile(too_fast)


def test_live_commands_from_commander(reduced) -> None:
    # The speed-command node's loop: apply each command at the integrator's time, hand the simulator the
    # trajectory from there on; the run follows the commands with continuous speed and phase.
    from rotor_rig.speed_command import SpeedCommand, SpeedCommander, SpeedLimits

    cmdr = SpeedCommander(SpeedLimits.from_config(reduced.model.config), 4000.0)
    sim = Simulator(reduced, cmdr.profile_at(0.0))
    chunks = [sim.advance(0.05)]
    for cmd in (SpeedCommand("goto", target_rpm=3500.0, rate_rpm_per_s=2000.0),
                SpeedCommand("goto", target_rpm=3900.0, rate_rpm_per_s=1000.0),  # while still ramping down
                SpeedCommand("estop")):
        t_int = integrator_time(sim)
        assert cmdr.apply(cmd, t_int).accepted
        sim.update_profile(cmdr.profile_at(t_int))
        chunks += [sim.advance(0.1)]
    w = np.concatenate([c.speed_rad_s for c in chunks])
    phi = np.concatenate([c.phase_rad for c in chunks])
    t = np.concatenate([c.t_s for c in chunks])
    np.testing.assert_allclose(w, cmdr.profile.omega(t), rtol=1e-12)
    np.testing.assert_allclose(phi, cmdr.profile.phase(t), rtol=1e-12)
    assert np.abs(np.diff(w / RPM)).max() * sim.fs_hz <= 5000.0 * (1 + 1e-6)  # no step, e-stop rate at most
    assert np.all(np.isfinite(chunks[-1].q))
    # A command applied at the last output sample instead, while ramping, changes the used past: rejected.
    t_late = sim.t_s - 1 / sim.fs_hz
    assert t_late < integrator_time(sim) and cmdr.status(t_late).mode == "estop"
    assert cmdr.apply(SpeedCommand("reset"), t_late).accepted
    assert cmdr.apply(SpeedCommand("dwell", duration_s=1.0), t_late).accepted
    with pytest.raises(ValueError, match="speed"):
        sim.update_profile(cmdr.profile_at(t_late))
