"""`RigRunner` without ROS: trajectories spliced on time or late, ``stop_at_s``, the lookahead queue,
`chunk_outputs` against the simulator it reads, and the `Pacer`'s schedule."""

from __future__ import annotations

import numpy as np
import pytest

from rotor_rig.config import load_config
from rotor_rig.errors import ConfigError
from rotor_rig.model import build_model
from rotor_rig.probes import ProbeSetup
from rotor_rig.reduced_model import reduce_model
from rotor_rig.rig import RigRunner, SpeedTrajectory
from rotor_rig.rig.pacing import Pacer
from rotor_rig.solver.simulator import Simulator
from rotor_rig.speed import RPM

CHUNK_S = 0.01


@pytest.fixture(scope="module")
def machine():
    cfg = load_config()
    return reduce_model(build_model(cfg)), ProbeSetup.default(cfg), cfg


def runner(machine, **kw) -> RigRunner:
    reduced, setup, cfg = machine
    return RigRunner(reduced, setup, cfg, chunk_s=CHUNK_S, **kw)


def hold(rpm: float, sequence: int = 1, start_s: float = 0.0) -> SpeedTrajectory:
    return SpeedTrajectory(sequence, (start_s,), (rpm,), "hold")


def ramp(start_s: float, rpm0: float, rpm1: float, duration_s: float, sequence: int = 2) -> SpeedTrajectory:
    return SpeedTrajectory(sequence, (start_s, start_s + duration_s), (rpm0, rpm1), "ramp",
                           mode_end_s=start_s + duration_s)


def test_splice_ahead_of_the_integrator_is_on_time(machine) -> None:
    r = runner(machine, lookahead_chunks=3)
    r.start(hold(3000.0))
    for _ in range(3):
        r.compute()
    s = r.splice(ramp(0.05, 3000.0, 3500.0, 0.2))
    assert (s.applied_s, s.late_s, s.rejected) == (0.05, 0.0, "")
    assert r.late_trajectories == 0
    assert r.sim.profile.omega(0.25) == pytest.approx(3500.0 * RPM, rel=1e-15)


def test_splice_behind_the_integrator_is_late_from_earliest_change(machine) -> None:
    r = runner(machine)
    r.start(hold(3000.0))
    r.compute()
    r.compute()
    expected = r.sim.earliest_change_s
    s = r.splice(ramp(0.005, 3000.0, 3500.0, 0.2))
    assert s.applied_s == expected and s.late_s == pytest.approx(expected - 0.005) and not s.rejected
    assert r.late_trajectories == 1 and r.applied_s == expected
    r.compute()
    _, _ = r.pop()
    _, _ = r.pop()
    _, out = r.pop()
    assert out.speed.trajectory_sequence == 2 and out.speed.trajectory_applied_s == expected
    assert out.speed.mode == "ramp"


def test_refused_splice_keeps_the_profile_and_says_why(machine) -> None:
    r = runner(machine)
    r.start(hold(3000.0))
    r.compute()
    before = r.sim.profile
    s = r.splice(SpeedTrajectory(2, (0.5, 0.5001), (3000.0, 1e7), "ramp"))  # an impossible acceleration
    assert s.rejected and r.sim.profile is before and r.trajectory.sequence == 1


def test_stop_at_s_ends_the_chunks_exactly(machine) -> None:
    r = runner(machine, lookahead_chunks=100, stop_at_s=0.05)
    r.start(hold(2000.0))
    while r.wants_chunk():
        assert r.compute()
    assert r.computed == 5 and r.at_stop() and not r.compute()
    assert r.sim.t_s == pytest.approx(0.05, abs=1e-9)


def test_lookahead_queue_hands_out_chunks_in_order(machine) -> None:
    r = runner(machine, lookahead_chunks=4)
    r.start(hold(2000.0))
    while r.wants_chunk():
        r.compute()
    assert r.ready == 4 and r.next_index == 0
    ks = [r.pop()[0] for _ in range(2)]
    assert ks == [0, 1] and r.next_index == 2 and r.published == 2
    assert r.t_published_s == pytest.approx(2 * CHUNK_S, abs=1e-9)
    assert r.wants_chunk()


def test_outputs_are_what_the_simulator_computed(machine) -> None:
    reduced, setup, cfg = machine
    traj = hold(2500.0)
    r = runner(machine)
    r.start(traj)
    r.compute()
    _, out = r.pop()
    sim = Simulator(reduced, traj.profile())
    chunk = sim.advance(CHUNK_S)
    np.testing.assert_array_equal(out.block.data, setup.block(sim, chunk).data)
    np.testing.assert_array_equal(out.keyphasor_s, chunk.keyphasor_t_s)
    assert out.clock_s == sim.t_s and out.speed.t_s == chunk.t_s[-1] == out.truth.t_s
    assert out.speed.speed_rad_s == chunk.speed_rad_s[-1] and out.speed.mode == "hold"
    assert [b.node for b in out.truth.bearings] == list(cfg.bearing.nodes)
    assert out.truth.rub.node == cfg.rub.node


def test_bad_initial_trajectory_does_not_start(machine) -> None:
    r = runner(machine)
    with pytest.raises(ConfigError, match="speed"):
        r.start(hold(-5.0))
    assert not r.started


def test_pacer_schedules_each_chunk_at_its_last_sample() -> None:
    p = Pacer(CHUNK_S, 2.0)  # twice real time: a 10-ms chunk every 5 ms
    p.anchor(100.0, 7, 0.07)
    assert p.due_s(7) == pytest.approx(100.005) and p.due_s(9) == pytest.approx(100.015)
    assert not p.is_late(7, 100.0075) and p.is_late(7, 100.0076)  # half a period of slack
    assert p.timer_period_ns() == 1_250_000 and Pacer(CHUNK_S, 0.0).timer_period_ns() == 0
    assert p.measured_rtf(101.0, 2.07) == pytest.approx(2.0) and p.measured_rtf(101.0, 2.07) == 0.0
