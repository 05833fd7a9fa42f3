"""Live fault commands on a `RigRunner` (`rotor_rig.rig.live_faults`): timed a lead ahead or at their time,
late when the integrator has passed it, refused with a reason; the ground truth carries the parameters in
force; and a run whose faults came live is reproduced bit for bit from its schedule in force."""

from __future__ import annotations

import numpy as np
import pytest

from rotor_rig.config import load_config
from rotor_rig.faults import FaultEntry, FaultSchedule
from rotor_rig.model import build_model
from rotor_rig.probes import ProbeSetup
from rotor_rig.reduced_model import reduce_model
from rotor_rig.rig import RigRunner, SpeedTrajectory
from rotor_rig.rig.live_faults import FaultRequest, request_fault

CHUNK_S = 0.01
HOLD = SpeedTrajectory(1, (0.0,), (3000.0,), "hold")


@pytest.fixture(scope="module")
def machine():
    cfg = load_config()
    return reduce_model(build_model(cfg)), ProbeSetup.default(cfg), cfg


def started(machine, faults: FaultSchedule | None = None, chunks: int = 0) -> RigRunner:
    reduced, setup, cfg = machine
    r = RigRunner(reduced, setup, cfg, chunk_s=CHUNK_S, lookahead_chunks=3)
    r.start(HOLD, faults=faults)
    for _ in range(chunks):
        r.compute()
        r.pop()
    return r


def test_as_soon_as_possible_is_the_lead_after_the_published_time(machine) -> None:
    r = started(machine, chunks=2)
    r.compute()  # the integrator one chunk ahead of what is published
    a = request_fault(r, FaultRequest("disk2.eccentricity", 1e-3, id=4), lead_s=0.05)
    assert a.accepted and a.reason == "" and a.command_id == 4 and a.late_s == 0.0
    assert a.requested_s == a.entry.t_s == pytest.approx(r.t_published_s + 0.05, abs=1 / r.sim.fs_hz)
    assert a.entry.t_s * r.sim.fs_hz == pytest.approx(round(a.entry.t_s * r.sim.fs_hz), abs=1e-6)  # a sample
    assert r.faults.entries == (a.entry,)


def test_an_entry_the_integrator_passed_is_late_from_the_earliest_change(machine) -> None:
    r = started(machine, chunks=3)
    earliest = r.sim.earliest_change_s
    a = request_fault(r, FaultRequest("rub.clearance", 0.3e-3, ramp_s=0.05, at_s=0.01))
    assert a.accepted and a.requested_s == 0.01
    assert a.entry == FaultEntry(earliest, "rub.clearance", 0.3e-3, 0.05)
    assert a.late_s == pytest.approx(earliest - 0.01)


@pytest.mark.parametrize(("request_", "named", "why"), [
    (FaultRequest("crack.element", 3.0), "crack.element", "build-time key"),
    (FaultRequest("stator.stiffness", 1e6), "stator.stiffness", "--set"),
    (FaultRequest("rub.gap", 1e-4), "rub.gap", "not a key a fault schedule can change"),
    (FaultRequest("rub.clearance", -1e-4), "rub.clearance", ""),
    (FaultRequest("stator.offset_x", 1.0), "stator.offset_x", ""),
    (FaultRequest("disk2.eccentricity", float("nan")), "disk2.eccentricity", "finite"),
    (FaultRequest("rub.clearance", 3e-4, ramp_s=-1.0), "ramp_s", "[0,"),
    (FaultRequest("rub.clearance", 3e-4, at_s=float("inf")), "at_s", "simulation time"),
])
def test_a_refused_command_says_why_and_leaves_the_schedule(machine, request_, named, why) -> None:
    r = started(machine, faults=FaultSchedule.of([FaultEntry(1.0, "disk1.phase_deg", 30.0)]), chunks=1)
    before = r.faults
    a = request_fault(r, request_)
    assert not a.accepted and named in a.reason and why in a.reason and "\n" not in a.reason
    assert r.faults is before


def test_no_command_before_the_run_starts(machine) -> None:
    reduced, setup, cfg = machine
    r = RigRunner(reduced, setup, cfg, chunk_s=CHUNK_S)
    a = request_fault(r, FaultRequest("disk2.eccentricity", 1e-3))
    assert not a.accepted and "initial speed trajectory" in a.reason


def test_ground_truth_carries_the_fault_parameters_in_force(machine) -> None:
    _, _, cfg = machine
    faults = FaultSchedule.of([FaultEntry(0.02, "stator.offset_x", 0.2e-3),
                               FaultEntry(0.02, "disk2.eccentricity", 2 * cfg.disk2.eccentricity),
                               FaultEntry(0.02, "bearing1.preload_n", 100.0)])
    r = started(machine, faults=faults)
    truths = []
    for _ in range(4):
        r.compute()
        truths.append(r.pop()[1].truth)
    before, after = truths[0].faults, truths[3].faults
    assert before.stator_offset_m == before.stator_xy_m == (0.0, 0.0)
    assert after.stator_offset_m == after.stator_xy_m == (0.2e-3, 0.0)  # a rigid stator is where it is put
    assert after.unbalances[1].moment == pytest.approx(2 * before.unbalances[1].moment, rel=1e-15)
    assert after.unbalances[0] == before.unbalances[0] and after.unbalances[1].node == cfg.disk2.node
    assert before.preloads_n[0] == (0.0, 0.0) and after.preloads_n[0] == pytest.approx((100.0, 0.0))
    assert after.rub_clearance_m == cfg.rub.clearance and after.crack_element == cfg.crack.element


def test_a_live_fault_run_is_reproduced_bit_for_bit_from_its_schedule(machine) -> None:
    """Live: a step asked as soon as possible, a ramp at a given time, one late; then the same run from the
    start schedule in force (the entries at their applied times)."""
    live = started(machine, faults=FaultSchedule.of([FaultEntry(0.03, "rub.friction", 0.2)]))
    blocks = []
    answers = []
    for k in range(30):
        live.compute()
        blocks.append(live.pop()[1].block.data)
        if k == 4:
            answers.append(request_fault(live, FaultRequest("disk2.eccentricity", 1.5e-3), lead_s=0.05))
        elif k == 8:
            request = FaultRequest("rub.clearance", 0.25e-3, ramp_s=0.08, at_s=0.12)
            answers.append(request_fault(live, request))
        elif k == 14:
            answers.append(request_fault(live, FaultRequest("stator.offset_y", -0.1e-3, at_s=0.1)))  # passed
    assert [a.accepted for a in answers] == [True, True, True]
    assert answers[2].late_s > 0 and answers[0].late_s == answers[1].late_s == 0.0
    assert len(live.faults) == 4

    replay = started(machine, faults=FaultSchedule.of(live.faults.entries))
    for k, data in enumerate(blocks):
        replay.compute()
        got = replay.pop()[1].block.data
        assert np.array_equal(got, data), (k, np.abs(got - data).max())
    # The faults did act: the same run without the live entries differs.
    plain = started(machine, faults=FaultSchedule.of([FaultEntry(0.03, "rub.friction", 0.2)]))
    for _ in range(len(blocks)):
        plain.compute()
        last = plain.pop()[1].block.data
    assert not np.array_equal(last, blocks[-1])
