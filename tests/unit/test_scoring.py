"""The matching rules of rotor_rig.scoring on hand-made episodes and events (exact counts and numbers)."""

from __future__ import annotations

import numpy as np
import pytest

from rotor_rig.diagnostics import Event
from rotor_rig.scoring import (
    Alarm,
    Episode,
    merge_alarms,
    rub_episodes,
    score_condition,
    score_run,
    summarise,
)

RPM = 6000.0  # one revolution = 0.01 s = one chunk


def rpm_fn(t):
    return np.full_like(np.asarray(t, dtype=float), RPM)


def contact_flags(n: int, on: list[range | int]) -> tuple[np.ndarray, np.ndarray]:
    t = 0.01 * np.arange(1, n + 1)
    c = np.zeros(n, dtype=bool)
    for r in on:
        c[[r] if isinstance(r, int) else list(r)] = True
    return t, c


def test_rub_episodes_merge_short_gaps_and_mark_short_touches_optional():
    t, c = contact_flags(200, [range(9, 19), range(21, 29), range(39, 49), 99])
    eps = rub_episodes(t, c, rpm_fn, chunk_s=0.01)
    assert [(round(e.start_s, 6), round(e.end_s, 6), e.required) for e in eps] == [
        (0.09, 0.29, True),  # the 2-revolution gap (< 3) is merged
        (0.39, 0.49, True),  # 10 revolutions after the previous one: separate
        (0.99, 1.0, False),  # one revolution: optional
    ]


def test_merge_alarms_over_planes_and_active_events_last_to_the_end():
    evs = [Event("rub", "disk2", 1.0, 2.0), Event("rub", "disk1", 1.5, 2.5), Event("rub", "brg1", 3.0, None),
           Event("oil_whirl", "disk2", 0.0, 1.0, order=0.47)]
    assert merge_alarms(evs, "rub", 10.0) == [Alarm("rub", 1.0, 2.5), Alarm("rub", 3.0, 10.0)]
    assert merge_alarms(evs, "oil_whirl", 10.0) == [Alarm("oil_whirl", 0.0, 1.0, (0.47,))]
    assert merge_alarms(evs, "rub", 10.0, probe="keyphasor") == []


def test_precision_recall_latency_and_false_alarms():
    eps = [Episode("rub", 0.09, 0.29), Episode("rub", 0.39, 0.49), Episode("rub", 0.99, 1.0, required=False)]
    alarms = [Alarm("rub", 0.12, 0.80),  # both required episodes, then 0.11 s past the last window (0.69)
              Alarm("rub", 1.0, 1.02),  # the optional episode only: neither true nor false
              Alarm("rub", 2.0, 2.5)]  # nothing
    s = score_condition("rub", eps, alarms, rpm_fn, t_from_s=0.0, t_end_s=3.6)
    assert (s.episodes, s.detected, s.optional) == (2, 2, 1)
    assert (s.alarms_true, s.alarms_false, s.alarms_optional) == (1, 2, 1)  # overhang of alarm 1 + alarm 3
    assert s.precision == pytest.approx(1 / 3)
    assert s.recall == 1.0
    assert s.latencies_revs == pytest.approx([3.0, 0.0])  # 0.03 s late; the second was already alarmed
    assert s.median_latency_revs == pytest.approx(1.5)
    assert s.false_alarms_per_hour == pytest.approx(2 / 0.001)
    d = score_condition("rub", eps, alarms, rpm_fn, t_from_s=0.0, t_end_s=3.6, raise_delay_revs=3.0)
    assert d.latencies_revs == pytest.approx([6.0, 3.0])


def test_early_tolerance_and_missed_episode():
    eps = [Episode("rub", 1.0, 2.0), Episode("rub", 5.0, 6.0)]
    ok = score_condition("rub", eps, [Alarm("rub", 0.96, 2.1)], rpm_fn, t_from_s=0.0, t_end_s=10.0)
    assert (ok.alarms_true, ok.alarms_false, ok.detected, ok.latencies_revs) == (1, 0, 1, [0.0])
    early = score_condition("rub", eps, [Alarm("rub", 0.90, 2.1)], rpm_fn, t_from_s=0.0, t_end_s=10.0)
    assert (early.alarms_true, early.alarms_false) == (1, 1)  # 10 revolutions early: 5 beyond the tolerance
    assert early.recall == 0.5


def test_start_up_makes_early_episodes_optional_and_drops_early_alarms():
    eps = [Episode("rub", 0.0, 0.3), Episode("rub", 2.0, 3.0)]
    alarms = [Alarm("rub", 0.1, 0.5), Alarm("rub", 2.0, 3.1)]
    s = score_condition("rub", eps, alarms, rpm_fn, t_from_s=1.0, t_end_s=4.0)
    assert (s.episodes, s.optional, s.alarms_true, s.alarms_false, s.detected) == (1, 1, 1, 0, 1)
    assert s.hours == pytest.approx(3.0 / 3600)


def test_order_error_is_to_the_nearest_true_line():
    eps = [Episode("oil_whirl", 1.0, 5.0, order=0.5277, orders=(0.5277, 0.4723))]
    alarms = [Alarm("oil_whirl", 1.2, 5.0, (0.469, 0.48))]
    s = score_condition("oil_whirl", eps, alarms, rpm_fn, t_from_s=0.0, t_end_s=5.0)
    assert s.order_errors == pytest.approx([0.0033, 0.0077])
    assert s.max_order_error == pytest.approx(0.0077)


def test_score_run_and_summarise():
    t, c = contact_flags(300, [range(100, 200)])
    events = [Event("rub", "disk2", 1.02, 2.1), Event("sensor_fault", "keyphasor", 2.5, 2.51),
              Event("sensor_fault", "blocks", 0.5, 0.6), Event("subharmonic", "disk1", 1.5, None, order=0.5)]
    lines = [{"condition": "line_transient", "onset_s": 1.4, "end_s": 1.8, "required": True, "order": 0.9}]
    sensor = [{"condition": "sensor_fault", "onset_s": 2.5, "end_s": 2.5, "required": True}]
    s = score_run(events=events, truth_t_s=t, truth_in_contact=c, speed_t_s=[0.0, 3.0], speed_rpm=[RPM, RPM],
                  line_episodes=lines, sensor_episodes=sensor, raise_delay_revs={"rub": 3.0})
    assert (s["rub"].detected, s["rub"].episodes, s["rub"].alarms_false) == (1, 1, 0)
    assert s["rub"].latencies_revs == pytest.approx([5.0])  # onset 2 revolutions after the start (1.00), + 3
    # The blocks fault is not scored.
    assert (s["sensor_fault"].detected, s["sensor_fault"].alarms_false) == (1, 0)
    # A line transient excuses an alarm while it lasts: the subharmonic alarm outlasting it by 1.0 s is false.
    sub = s["subharmonic"]
    assert (sub.episodes, sub.alarms_optional, sub.alarms_false) == (0, 1, 1)
    total = summarise([s, s])
    assert (total["rub"].detected, total["rub"].episodes) == (2, 2)
    assert total["rub"].hours == pytest.approx(2 * 3.0 / 3600)


def test_fault_episodes_score_every_machine_condition_and_deadlines_replace_latency():
    """An unbalance change (an instant), a preload (to the end) and a crack on a run-up (with a deadline):
    each matched by its own condition's events; the crack's alarm raised before the deadline counts as in
    time and leaves the median latency; an alarm of the wrong condition is a false alarm of that one."""
    faults = [{"condition": "unbalance_change", "onset_s": 0.5, "end_s": 0.5, "required": True},
              {"condition": "preload", "onset_s": 1.0, "end_s": 2.0, "required": True},
              {"condition": "crack", "onset_s": 0.2, "end_s": 2.0, "deadline_s": 1.5, "required": True}]
    events = [Event("unbalance_change", "machine", 0.5, clear_s=0.56), Event("preload", "machine", 1.03),
              Event("crack", "machine", 1.2), Event("unbalance_change", "machine", 1.5, clear_s=1.56)]
    t, c = contact_flags(200, [])
    s = score_run(events=events, truth_t_s=t, truth_in_contact=c, speed_t_s=[0.0, 2.0],
                  speed_rpm=[RPM, RPM], fault_episodes=faults, t_from_s=0.1,
                  raise_delay_revs={"unbalance_change": 6.0, "preload": 3.0, "crack": 3.0})
    u, p, k = s["unbalance_change"], s["preload"], s["crack"]
    assert (u.detected, u.episodes, u.alarms_true, u.alarms_false) == (1, 1, 1, 1)
    assert u.latencies_revs == [pytest.approx(6.0)]
    assert (p.detected, p.alarms_false) == (1, 0) and p.latencies_revs == [pytest.approx(3.0 + 3.0)]
    assert (k.detected, k.deadline_episodes, k.deadlines_met, k.latencies_revs) == (1, 1, 1, [])
    late = [Event("crack", "machine", 1.6)]
    k = score_run(events=late, truth_t_s=t, truth_in_contact=c, speed_t_s=[0.0, 2.0], speed_rpm=[RPM, RPM],
                  fault_episodes=faults, t_from_s=0.1)["crack"]
    assert (k.detected, k.deadlines_met) == (1, 0)  # matched, but after the run-up ended
