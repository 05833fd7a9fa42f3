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
* ``unbalance_change``, ``preload``, ``crack``: the fault episodes `rotor_rig.scenarios.TruthRecorder`
  labels from the parameters the simulation had in force: an unbalance change at each change of an
  unbalance vector (an instant for a step), a preload while a journal preload acts, a crack while the
  model's crack has a stiffness loss; a crack on a speed sweep from the entry into the half-power band of
  its 2X peak (noise-free orbits) to the end, with a *deadline*, the end of the sweep.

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
  delay to the decision (for a detector's own events, ``rotor-rig score --events``, nothing is added: its
  onset is taken as when it decided); reported as the median over detected required episodes without a
  deadline;
* an episode with a deadline (a crack on a run-up) is detected in time when its first matching alarm is
  raised (onset plus the raise delay) by the deadline; ``deadlines_met`` / ``deadline_episodes`` count them
  and its latency is left out of the median;
* false alarms per hour = false alarms / scored hours (from ``score_from_s`` to the end);
* order error (lines) = the distance from |order| of each matched event to the nearest |order| of the
  episode's true lines (the lines of at least half the strongest over the episode; an oil whirl comes with
  its mirror 1 − ω), over every event (every plane) of the matched alarms that reports an order.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .config import RigConfig, load_config
from .errors import ConfigError, RotorRigError

__all__ = ["Alarm", "ConditionScore", "Episode", "REQUIREMENTS", "SCORED", "load_config_over", "merge_alarms",
           "raise_delays", "rub_episodes", "run_name", "score_condition", "score_dir", "score_one",
           "score_detector", "summarise", "truth_episodes"]

SCORED = ("rub", "oil_whirl", "subharmonic", "unbalance_change", "preload", "crack", "sensor_fault")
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
    deadline_s: float | None = None  # found by then (a crack on a run-up: the end of the sweep)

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
    deadline_episodes: int = 0  # required episodes with a deadline
    deadlines_met: int = 0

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
                  "hours", "deadline_episodes", "deadlines_met"):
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
                "max_order_error": self.max_order_error, "deadline_episodes": self.deadline_episodes,
                "deadlines_met": self.deadlines_met,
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
        s.deadline_episodes += e.deadline_s is not None
        first = [a for a, h in zip(als, hits, strict=True) if i in h]
        if first:
            s.detected += 1
            onset = min(a.onset_s for a in first)
            if e.deadline_s is not None:
                decided = onset + raise_delay_revs * _rev_s(onset, rpm_fn)
                s.deadlines_met += decided <= e.deadline_s + 1e-9
                continue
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
              sensor_episodes: Iterable[dict] = (), fault_episodes: Iterable[dict] = (),
              t_from_s: float = 0.0, t_end_s: float | None = None,
              chunk_s: float = 0.01, raise_delay_revs: dict[str, float] | None = None
              ) -> dict[str, ConditionScore]:
    """Score one run: rub episodes from the per-chunk ground truth, line, sensor and fault episodes as
    `rotor_rig.scenarios.TruthRecorder.truth` stores them, the monitor's ``events``; the speed converts
    revolutions to time."""
    st, sv = np.asarray(speed_t_s, dtype=float), np.asarray(speed_rpm, dtype=float)

    def rpm_fn(t: Any) -> Any:
        return np.interp(t, st, sv)

    tt = np.asarray(truth_t_s, dtype=float)
    t_end = float(t_end_s if t_end_s is not None else (tt[-1] if len(tt) else st[-1]))
    events = list(events)
    eps = truth_episodes(truth_t_s=tt, truth_in_contact=truth_in_contact, rpm_fn=rpm_fn,
                         line_episodes=line_episodes, sensor_episodes=sensor_episodes,
                         fault_episodes=fault_episodes, chunk_s=chunk_s)
    out = {}
    for c in SCORED:
        alarms = merge_alarms(events, c, t_end, probe="keyphasor" if c == "sensor_fault" else None)
        out[c] = score_condition(c, eps, alarms, rpm_fn, t_from_s=t_from_s, t_end_s=t_end,
                                 raise_delay_revs=(raise_delay_revs or {}).get(c, 0.0))
    return out


def truth_episodes(*, truth_t_s: Sequence[float], truth_in_contact: Sequence[bool], rpm_fn: RpmFn,
                   line_episodes: Iterable[dict] = (), sensor_episodes: Iterable[dict] = (),
                   fault_episodes: Iterable[dict] = (), chunk_s: float = 0.01) -> list[Episode]:
    """Every true episode of a run, as `score_run` matches alarms to them: rub from the per-chunk ground
    truth, and the line, sensor and fault episodes of `rotor_rig.scenarios.TruthRecorder.truth`."""
    eps = rub_episodes(np.asarray(truth_t_s, dtype=float), truth_in_contact, rpm_fn, chunk_s=chunk_s)
    for e in line_episodes:
        if e["condition"] == "line_transient":  # neither whirl nor subharmonic: an alarm of either is excused
            for c in ("oil_whirl", "subharmonic"):
                eps.append(Episode(c, float(e["onset_s"]), float(e["end_s"]), False, e.get("order")))
            continue
        eps.append(Episode(e["condition"], float(e["onset_s"]), float(e["end_s"]), bool(e["required"]),
                           e.get("order"), tuple(float(o) for o in e.get("orders", ()))))
    for e in sensor_episodes:
        eps.append(Episode("sensor_fault", float(e["onset_s"]), float(e["end_s"]), bool(e["required"])))
    for e in fault_episodes:
        deadline = e.get("deadline_s")
        eps.append(Episode(e["condition"], float(e["onset_s"]), float(e["end_s"]), bool(e["required"]),
                           deadline_s=None if deadline is None else float(deadline)))
    return eps


# ----------------------------------------------------------------------------------------------------------
# Scoring recorded bags: one run (`score_one`) or a folder of scenario runs with the suite's requirements
# (`score_dir`), as `rotor-rig score` prints them


REQUIREMENTS = {"recall": 0.95, "precision": 0.95, "median_latency_revs": 10.0, "line_order_error": 0.01}
LONG_FA_RUN = "long_clean_noisy_5200"


def _is_bag_dir(path: Path) -> bool:
    return any(path.glob("*.mcap")) or (path / "metadata.yaml").exists()


def _find_runs(path: Path) -> list[tuple[Path, Path | None]]:
    """(bag, scenario.json or None) for a scenario or run dir (holding bag/), a bag dir, an .mcap file, a
    folder of scenario dirs or a dataset (`rotor-rig dataset`: its runs/)."""
    def one(bag: Path, sj: Path) -> list[tuple[Path, Path | None]]:
        return [(bag, sj if sj.exists() else None)]

    if path.is_file():
        return one(path, path.parent.parent / "scenario.json")
    if _is_bag_dir(path):
        return one(path, path.parent / "scenario.json")
    if (path / "bag").is_dir():
        return one(path / "bag", path / "scenario.json")
    if (path / "dataset.json").is_file() and (path / "runs").is_dir():  # `rotor-rig dataset`'s layout
        return _find_runs(path / "runs")
    runs = []
    # A dataset run still being written (or cut short) is a .partial directory: not a run yet.
    for d in sorted(p for p in path.iterdir() if p.is_dir()) if path.is_dir() else ():
        if d.suffix == ".partial":
            continue
        if _is_bag_dir(d) or (d / "bag").is_dir():
            runs += _find_runs(d)
    if not runs:
        raise ConfigError("path", str(path), "a bag directory, a scenario directory or a folder of them")
    return runs


def _scenario_doc(path: Path) -> dict[str, Any]:
    """scenario.json, checked for what scoring reads (ConfigError naming the file otherwise)."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        sc = doc["scenario"]
        _ = (doc["truth"], sc["name"], float(sc["score_from_s"]), dict(sc.get("overrides") or {}))
        return doc
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError, ValueError) as e:
        why = " ".join(str(e).split()) or type(e).__name__
        if isinstance(e, KeyError):
            why = f"no {e.args[0]!r}"
        raise ConfigError("path", str(path), f"a scenario.json as 'rotor-rig scenarios' writes it ({why})"
                          ) from None


def run_name(bag: Path, scenario_json: Path | None) -> str:
    """The name a run is scored under: its scenario's, else its run directory's (``<run>/bag``), else its bag
    directory's or ``.mcap`` file's."""
    if scenario_json is not None:
        return str(_scenario_doc(scenario_json)["scenario"]["name"])
    if bag.is_file():
        return bag.stem
    return bag.parent.name if bag.name == "bag" else bag.name


def score_one(bag: Path, scenario_json: Path | None, *, config_file: Path | None = None,
              overrides: tuple[str, ...] | list[str] = (), warn: Any = None,
              events: Sequence[Any] | None = None, events_topic: str | None = None) -> dict[str, Any]:
    """Score one bag's events against its ground truth; the per-condition scores and the events scored.

    ``events``: a detector's events (`rotor_rig.diagnostics.Event`, e.g. `read_events_file`);
    ``events_topic``: the ConditionEvents a node published on that topic, as the bag recorded them
    (`rotor_rig.recording.recorded_events`); by default
    the bag is diagnosed offline by `rotor_rig.diagnostics.Monitor`, with the configuration the bag recorded
    (else ``scenario.json``'s overrides, else the preset after a ``warn`` line), ``config_file`` and
    ``overrides`` on top. The matching rules are the same either way (this module's docstring).
    """
    from .bag.rig import bag_config, read_machine
    from .recording import diagnose_recording, monitor_config, read_recording, recorded_events

    doc = _scenario_doc(scenario_json) if scenario_json is not None else None
    try:
        rec = read_recording(bag)
    except RotorRigError as e:
        if "no rig messages" in str(e):
            raise ConfigError("path", str(bag), f"a rig bag, not one with no rig messages ({e})") from None
        raise
    if read_machine(rec.bag_dir) is None and doc is not None:
        # A scenario bag written before bags carried their machine: its scenario.json has the overrides.
        cfg = load_config(config_file)
        sc_overrides = doc["scenario"].get("overrides") or {}
        cfg = load_config_over(cfg.with_overrides(sc_overrides) if sc_overrides else cfg, overrides)
    else:
        cfg = bag_config(rec.bag_dir, config_file, overrides, warn=warn)
    if doc is not None:
        truth = doc["truth"]
        t_from = float(doc["scenario"]["score_from_s"])
    else:
        truth, t_from = {}, 0.0
    name = run_name(bag, scenario_json)
    w0 = time.perf_counter()
    if events is None and events_topic is not None:
        events = recorded_events(rec.bag_dir, events_topic)
    if events is None:
        events = list(diagnose_recording(rec, cfg).events)
        delays = raise_delays(monitor_config(cfg))
    else:  # a detector's onset is taken as when it decided: nothing is added to its latency
        events, delays = list(events), {}
    if not len(rec.truth_t_s) and not len(rec.speed_t_s):
        raise ConfigError("path", str(bag), "a rig bag with /rig/ground_truth or /rig/speed messages")
    t_end = float(rec.truth_t_s[-1]) if len(rec.truth_t_s) else float(rec.speed_t_s[-1])
    scores = score_run(events=events, truth_t_s=rec.truth_t_s, truth_in_contact=rec.truth_in_contact,
                       speed_t_s=rec.speed_t_s, speed_rpm=rec.speed_rpm,
                       line_episodes=truth.get("line_episodes", ()),
                       sensor_episodes=truth.get("sensor_episodes", ()),
                       fault_episodes=truth.get("fault_episodes", ()), t_from_s=t_from, t_end_s=t_end,
                       raise_delay_revs=delays)
    wall = time.perf_counter() - w0
    return {"scenario": name, "bag": str(bag), "duration_s": t_end, "truth": truth.get("conditions", []),
            "description": doc["scenario"]["description"] if doc else "",
            "scores": scores, "wall_s": wall,
            "events": [{"condition": e.condition, "probe": e.probe, "onset_s": e.onset_s,
                        "clear_s": e.clear_s, "order": e.order, "detail": e.detail}
                       for e in events if e.condition in SCORED],
            "other_events": {c: n for c, n in _other_events(events, t_from).items() if n}}


def _other_events(events: list[Any], t_from_s: float) -> dict[str, int]:
    """Events of the conditions that are not scored (levels, resonance, chaos, sensor faults other than the
    keyphasor's) that reach past ``t_from_s``, per condition: they have no truth to match, so they are
    counted, not scored."""
    out: dict[str, int] = {}
    for e in events:
        if e.condition in SCORED and (e.condition != "sensor_fault" or e.probe == "keyphasor"):
            continue
        if e.clear_s is None or e.clear_s >= t_from_s:
            out[e.condition] = out.get(e.condition, 0) + 1
    return out


def load_config_over(cfg: RigConfig, overrides: tuple[str, ...] | list[str]) -> RigConfig:
    """``cfg`` with ``--set`` strings applied in order."""
    from .config import parse_override

    for text in overrides:
        cfg = cfg.with_overrides(dict([parse_override(text)]))
    return cfg


def raise_delays(mc: Any) -> dict[str, float]:
    """Revolutions between an event's onset and the monitor raising it: the rub latch needs ``n_on``
    revolutions; a spectrum event's onset is the start of the last revolution of its window (one more), and
    a fractional line is raised ``subharmonic_n_on`` of its windows (``spectrum_every × subharmonic_every``
    revolutions apart) after the first; an unbalance change is decided ``step_gap + step_after``
    revolutions after its step; a preload or a crack at constant speed ``n_on`` after its first revolution
    of evidence."""
    m = mc.machine
    sub = 1.0 + (mc.subharmonic_n_on - 1) * mc.spectrum_every * mc.subharmonic_every
    return {"rub": float(mc.rub.n_on), "oil_whirl": 1.0, "subharmonic": float(sub), "sensor_fault": 0.0,
            "unbalance_change": float(m.step_gap + m.step_after), "preload": float(m.n_on),
            "crack": float(m.n_on)}


def _at_least(v: float | None, target: float) -> bool:
    return bool(v is not None and v >= target)


def _requirements(total: dict[str, ConditionScore], runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Per scored condition recall and precision >= 0.95 and median latency <= 10 revolutions (episodes with
    a deadline: each found by it), every line event within 0.01 order, and no false alarm of any scored
    condition in the clean runs and the long false-alarm run."""
    out: dict[str, Any] = {}
    for c in SCORED:
        t = total[c]
        out[f"{c}_recall"] = {"value": t.recall, "target": ">= 0.95",
                              "met": _at_least(t.recall, REQUIREMENTS["recall"])}
        out[f"{c}_precision"] = {"value": t.precision, "target": ">= 0.95",
                                 "met": _at_least(t.precision, REQUIREMENTS["precision"])}
        if t.latencies_revs or not t.deadline_episodes:
            lat = t.median_latency_revs
            out[f"{c}_median_latency_revs"] = {"value": lat, "target": "<= 10",
                                               "met": bool(lat is not None
                                                           and lat <= REQUIREMENTS["median_latency_revs"])}
        if t.deadline_episodes:
            out[f"{c}_found_by_deadline"] = {"value": f"{t.deadlines_met}/{t.deadline_episodes}",
                                             "target": "all (before the run-up ends)",
                                             "met": bool(t.deadlines_met == t.deadline_episodes)}
    errs = total["oil_whirl"].order_errors + total["subharmonic"].order_errors
    out["line_order_error"] = {"value": max(errs) if errs else None, "target": "<= 0.01 (every event)",
                               "met": bool(errs) and bool(max(errs) <= REQUIREMENTS["line_order_error"])}
    quiet = [r for r in runs if not r["truth"] or r["scenario"] == LONG_FA_RUN]
    if quiet:
        fa = int(sum(r["scores"][c].alarms_false for r in quiet for c in SCORED))
        out["clean_runs_false_alarms"] = {"value": fa, "target": f"0 (in {len(quiet)} clean runs, the long "
                                          "run included)", "met": fa == 0}
    return out


def score_dir(path: Path, log: Any = None, *, config_file: Path | None = None,
              overrides: tuple[str, ...] | list[str] = (), warn: Any = None,
              events: dict[str, Sequence[Any]] | None = None, events_topic: str | None = None
              ) -> dict[str, Any]:
    """Score every run under ``path``: per run, per condition, the suite totals and the requirements.

    ``events``: a detector's events per run name (`run_name`; `read_events_file`) instead of our monitor's.
    A name that is no run under ``path`` is a `ConfigError`; a run the mapping lacks is scored with no
    events, after a ``warn`` line. ``events_topic``: each bag's recorded ConditionEvents on that topic.
    """
    w0 = time.perf_counter()
    found = [(bag, sj, run_name(bag, sj)) for bag, sj in _find_runs(path)]
    if events is not None:
        names = [n for _, _, n in found]
        for n in events:
            if n not in names:
                raise ConfigError("--events", f"run {n!r}", f"a run under {path}: " + ", ".join(names))
        missing = [n for n in names if n not in events]
        if missing and warn is not None:
            warn(f"no events given for {len(missing)} run(s), scored as a detector that raised none: "
                 + ", ".join(missing))
    runs = []
    for bag, sj, name in found:
        theirs = None if events is None else events.get(name, [])
        r = score_one(bag, sj, config_file=config_file, overrides=overrides, warn=warn, events=theirs,
                      events_topic=events_topic)
        runs.append(r)
        if log is not None:
            log(f"scored {r['scenario']} ({r['duration_s']:.0f} s of data in {r['wall_s']:.1f} s)")
    total = summarise([r["scores"] for r in runs])
    return {"runs": runs, "total": total, "requirements": _requirements(total, runs),
            "wall_s": time.perf_counter() - w0}


def score_detector(path: Path, detector: Callable[[Any], Iterable[Any]], log: Any = None, *,
                   warn: Any = None) -> dict[str, Any]:
    """Run an offline ``detector`` over every run under ``path`` and score its events, as `score_dir`.

    ``detector(signals)`` gets each run as `rotor_rig.recording.ProbeSignals` (`open_recording`: probe
    channels, keyphasor, speed, design data, no ground truth) and returns its events: `Event` objects, or
    dicts in the ``diagnose --json`` schema (`rotor_rig.diagnostics.event_io`). The result is `score_dir`'s:
    per run, per condition, the totals and the requirements.
    """
    from .diagnostics import Event
    from .diagnostics.event_io import event_from_json
    from .recording import open_recording

    events: dict[str, list[Any]] = {}
    for bag, sj in _find_runs(Path(path)):
        name = run_name(bag, sj)
        found = detector(open_recording(bag))
        events[name] = [e if isinstance(e, Event)
                        else event_from_json(e, f"{name}: detector event {i + 1}", param="detector")
                        for i, e in enumerate(found or ())]
        if log is not None:
            log(f"ran the detector on {name}: {len(events[name])} events")
    return score_dir(Path(path), log=log, warn=warn, events=events)
