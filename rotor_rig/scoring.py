"""Scoring diagnosed events against the simulator's ground truth (ROS-free).

The contract of the score
-------------------------

**Truth episodes.**

* ``rub``: from the published ground truth, one flag per 10-ms chunk (in contact if any sample of the chunk
  touched). Each in-contact chunk covers ``[t_last - chunk_s, t_last]``; touching chunks are joined, and
  episodes separated by a gap shorter than ``merge_revs`` (3) revolutions are merged. An episode is
  *required* when it lasts at least ``min_revs`` (5) revolutions, else *optional* (a touch too short for any
  monitor that needs a few revolutions of evidence).
* ``oil_whirl`` / ``subharmonic``: measured from the simulation itself, on the noise-free orbits of the four
  measurement planes (`rotor_rig.scenarios.TruthRecorder`): windows of 32 revolutions in shaft phase (step
  8), in any plane a line with |order| in [0.1, 0.9] of at least 5 % of that plane's 1X and 1 µm. Runs of
  windows with a line form an episode (onset: the end of its first window), required when it spans at least
  3 windows; its true lines are measured over the whole episode in one window (Hann, Gaussian peak
  interpolation), and the strongest decides the kind: within 0.01 of p/q (q <= 5) a subharmonic, a forward
  line at 0.35-0.55X an oil whirl, anything else a line transient (a free vibration after a jump), an optional
  episode of both conditions.
* ``sensor_fault`` (keyphasor): one required episode at each keyphasor pulse that was not delivered.

**Alarms.** The monitor's events of one condition are merged over planes into alarms: overlapping intervals
``[onset, clear]`` (an event still active at the end lasts to the end) become one alarm. Only keyphasor
events count for ``sensor_fault``.

**Start-up.** A scenario's ``score_from_s`` makes the episodes that end before it optional and drops the
alarms that clear before it; everything reaching past it counts with its true times.

**Matching.** An alarm matches an episode when it overlaps ``[start - early, end + late]``, with ``early`` =
5 revolutions (the rub indicator warns at 95 % of the stator gap, on a run-up a few revolutions before the
contact) and ``late`` = 20 revolutions (the rub alarm clears after 10 quiet revolutions; spectrum-based alarms
need a window to clear). Revolutions convert to time at the speed there.

* precision = alarms matching an episode / (alarms matching an episode + false alarms); an alarm matching
  only optional episodes counts in neither. False alarms are the alarms matching no episode, plus each piece
  of a matching alarm that lies outside the windows of its episodes (an alarm that stays raised more than
  ``late`` after the condition ended, or rose more than ``early`` before it: one false alarm per piece);
* recall = required episodes matched by an alarm / required episodes;
* latency (revolutions) = (onset of the first matching alarm - episode start) × speed, clipped at 0, plus the
  revolutions the monitor needs after an alarm's onset before it raises it (``raise_delay_revs``: for rub the
  latch's ``n_on``, as an event's onset is the start of the first revolution of evidence), so that it is the
  delay to the decision; reported as the median over detected required episodes;
* false alarms per hour = false alarms / scored hours (from ``score_from_s`` to the end);
* order error (lines) = the distance from |order| of each matched event to the nearest |order| of the
  episode's true lines (the lines of at least half the strongest over the episode; an oil whirl comes with
  its mirror 1 − ω), over every event (every plane) of the matched alarms that reports an order.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

__all__ = ["Alarm", "ConditionScore", "Episode", "SCORED", "merge_alarms", "rub_episodes", "score_condition",
           "summarise"]

SCORED = ("rub", "oil_whirl", "subharmonic", "sensor_fault")
MERGE_REVS = 3.0
MIN_REVS = 5.0
EARLY_REVS = 5.0
LATE_REVS = 20.0

RpmFn = Callable[[Any], Any]


@dataclass(frozen=True)
class Episode:
    """A true occurrence of a condition over [start_s, end_s]."""

    condition: str
    start_s: float
    end_s: float
    required: bool = True
    order: float | None = None
    orders: tuple[float, ...] = ()  # every true line of the episode (lines); order is the strongest

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class Alarm:
    """Events of one condition merged over planes: [onset_s, clear_s], with the orders they reported."""

    condition: str
    onset_s: float
    clear_s: float
    orders: tuple[float, ...] = ()


@dataclass
class ConditionScore:
    """Counts of one condition (one scenario or a sum)."""

    condition: str
    episodes: int = 0  # required
    detected: int = 0
    optional: int = 0
    alarms_true: int = 0
    alarms_false: int = 0
    alarms_optional: int = 0
    hours: float = 0.0
    latencies_revs: list[float] = field(default_factory=list)
    order_errors: list[float] = field(default_factory=list)

    @property
    def precision(self) -> float | None:
        n = self.alarms_true + self.alarms_false
        return self.alarms_true / n if n else None

    @property
    def recall(self) -> float | None:
        return self.detected / self.episodes if self.episodes else None

    @property
    def median_latency_revs(self) -> float | None:
        return float(np.median(self.latencies_revs)) if self.latencies_revs else None

    @property
    def false_alarms_per_hour(self) -> float:
        return self.alarms_false / self.hours if self.hours > 0 else 0.0

    @property
    def max_order_error(self) -> float | None:
        return float(np.max(self.order_errors)) if self.order_errors else None

    def add(self, other: ConditionScore) -> None:
        for k in ("episodes", "detected", "optional", "alarms_true", "alarms_false", "alarms_optional",
                  "hours"):
            setattr(self, k, getattr(self, k) + getattr(other, k))
        self.latencies_revs += other.latencies_revs
        self.order_errors += other.order_errors

    def to_dict(self) -> dict[str, Any]:
        return {"condition": self.condition, "episodes": self.episodes, "detected": self.detected,
                "optional_episodes": self.optional, "alarms_true": self.alarms_true,
                "alarms_false": self.alarms_false, "alarms_optional_only": self.alarms_optional,
                "hours": self.hours, "precision": self.precision, "recall": self.recall,
                "median_latency_revs": self.median_latency_revs, "latencies_revs": list(self.latencies_revs),
                "false_alarms_per_hour": self.false_alarms_per_hour,
                "max_order_error": self.max_order_error,
                "median_order_error": float(np.median(self.order_errors)) if self.order_errors else None}


def _revs(t0: float, t1: float, rpm_fn: RpmFn) -> float:
    """Revolutions between two instants at the speed of their midpoint."""
    return float((t1 - t0) * float(rpm_fn(0.5 * (t0 + t1))) / 60.0)


def _rev_s(t: float, rpm_fn: RpmFn) -> float:
    return 60.0 / max(float(rpm_fn(t)), 1e-9)


def rub_episodes(chunk_t_last: Sequence[float], in_contact: Sequence[bool], rpm_fn: RpmFn, *,
                 chunk_s: float = 0.01, merge_revs: float = MERGE_REVS, min_revs: float = MIN_REVS
                 ) -> list[Episode]:
    """Rub episodes from per-chunk contact flags (see the module docstring)."""
    t = np.asarray(chunk_t_last, dtype=float)
    c = np.asarray(in_contact, dtype=bool)
    spans: list[list[float]] = []
    for ti, ci in zip(t, c, strict=True):
        if not ci:
            continue
        a, b = ti - chunk_s, ti
        if spans and a - spans[-1][1] < merge_revs * _rev_s(a, rpm_fn) - 1e-9:
            spans[-1][1] = b
        else:
            spans.append([a, b])
    return [Episode("rub", a, b, _revs(a, b, rpm_fn) >= min_revs - 1e-9) for a, b in spans]


def merge_alarms(events: Iterable[Any], condition: str, t_end_s: float, probe: str | None = None
                 ) -> list[Alarm]:
    """Events (``rotor_rig.diagnostics.Event``) of ``condition`` merged over planes into alarms."""
    evs = sorted((e for e in events if e.condition == condition and (probe is None or e.probe == probe)),
                 key=lambda e: e.onset_s)
    out: list[list[Any]] = []
    for e in evs:
        a = float(e.onset_s)
        b = float(t_end_s if e.clear_s is None else e.clear_s)
        order = () if e.order is None else (float(e.order),)
        if out and a <= out[-1][1]:
            out[-1][1] = max(out[-1][1], b)
            out[-1][2] += order
        else:
            out.append([a, b, order])
    return [Alarm(condition, a, b, tuple(o)) for a, b, o in out]


def score_condition(condition: str, episodes: Sequence[Episode], alarms: Sequence[Alarm], rpm_fn: RpmFn, *,
                    t_from_s: float, t_end_s: float, early_revs: float = EARLY_REVS,
                    late_revs: float = LATE_REVS, raise_delay_revs: float = 0.0) -> ConditionScore:
    """Match ``alarms`` to ``episodes`` of one condition (see the module docstring)."""
    eps = [e if e.end_s >= t_from_s else replace(e, required=False)
           for e in episodes if e.condition == condition]
    als = [a for a in alarms if a.condition == condition and a.clear_s >= t_from_s]
    s = ConditionScore(condition, hours=max(t_end_s - t_from_s, 0.0) / 3600.0)
    s.episodes = sum(e.required for e in eps)
    s.optional = sum(not e.required for e in eps)
    windows = [(e.start_s - early_revs * _rev_s(e.start_s, rpm_fn),
                e.end_s + late_revs * _rev_s(e.end_s, rpm_fn)) for e in eps]
    hits = [[i for i, (w0, w1) in enumerate(windows) if a.onset_s <= w1 and a.clear_s >= w0] for a in als]
    for a, h in zip(als, hits, strict=True):
        if not h:
            s.alarms_false += 1
            continue
        if any(eps[i].required for i in h):
            s.alarms_true += 1
        else:
            s.alarms_optional += 1
        s.alarms_false += _uncovered(a, [windows[i] for i in h], t_from_s)
        for i in h:
            true = eps[i].orders or (() if eps[i].order is None else (eps[i].order,))
            if true:
                s.order_errors += [min(abs(abs(o) - abs(t)) for t in true) for o in a.orders]
    for i, e in enumerate(eps):
        if not e.required:
            continue
        first = [a for a, h in zip(als, hits, strict=True) if i in h]
        if first:
            s.detected += 1
            onset = min(a.onset_s for a in first)
            lat = _revs(e.start_s, onset, rpm_fn) if onset > e.start_s else 0.0
            s.latencies_revs.append(max(0.0, lat) + raise_delay_revs)
    return s


def _uncovered(a: Alarm, windows: Sequence[tuple[float, float]], t_from_s: float) -> int:
    """Pieces of an alarm (after ``t_from_s``) outside the windows of the episodes it matches."""
    t, n = max(a.onset_s, t_from_s), 0
    for w0, w1 in sorted(windows):
        if w0 > t + 1e-9:
            n += 1
        t = max(t, w1)
    return n + (a.clear_s > t + 1e-9)


def summarise(per_scenario: Sequence[dict[str, ConditionScore]]) -> dict[str, ConditionScore]:
    """Sum the per-scenario scores of each condition over a suite."""
    total = {c: ConditionScore(c) for c in SCORED}
    for sc in per_scenario:
        for c, s in sc.items():
            total[c].add(s)
    return total


def score_run(*, events: Iterable[Any], truth_t_s: Sequence[float], truth_in_contact: Sequence[bool],
              speed_t_s: Sequence[float], speed_rpm: Sequence[float], line_episodes: Iterable[dict] = (),
              sensor_episodes: Iterable[dict] = (), t_from_s: float = 0.0, t_end_s: float | None = None,
              chunk_s: float = 0.01, raise_delay_revs: dict[str, float] | None = None
              ) -> dict[str, ConditionScore]:
    """Score one run: rub episodes from the per-chunk ground truth, line and sensor episodes as
    `rotor_rig.scenarios.TruthRecorder.truth` stores them, the monitor's ``events``; the speed converts
    revolutions to time."""
    st, sv = np.asarray(speed_t_s, dtype=float), np.asarray(speed_rpm, dtype=float)

    def rpm_fn(t: Any) -> Any:
        return np.interp(t, st, sv)

    tt = np.asarray(truth_t_s, dtype=float)
    t_end = float(t_end_s if t_end_s is not None else (tt[-1] if len(tt) else st[-1]))
    events = list(events)
    eps = rub_episodes(tt, truth_in_contact, rpm_fn, chunk_s=chunk_s)
    for e in line_episodes:
        if e["condition"] == "line_transient":  # neither whirl nor subharmonic: an alarm of either is excused
            for c in ("oil_whirl", "subharmonic"):
                eps.append(Episode(c, float(e["onset_s"]), float(e["end_s"]), False, e.get("order")))
            continue
        eps.append(Episode(e["condition"], float(e["onset_s"]), float(e["end_s"]), bool(e["required"]),
                           e.get("order"), tuple(float(o) for o in e.get("orders", ()))))
    for e in sensor_episodes:
        eps.append(Episode("sensor_fault", float(e["onset_s"]), float(e["end_s"]), bool(e["required"])))
    out = {}
    for c in SCORED:
        alarms = merge_alarms(events, c, t_end, probe="keyphasor" if c == "sensor_fault" else None)
        out[c] = score_condition(c, eps, alarms, rpm_fn, t_from_s=t_from_s, t_end_s=t_end,
                                 raise_delay_revs=(raise_delay_revs or {}).get(c, 0.0))
    return out
