"""Labelled datasets: N seeded random rig runs drawn from the fault library, and their index.

Run ``i`` of a dataset with seed ``S`` is a `rotor_rig.scenarios.Scenario` drawn from
``numpy.random.default_rng([S, i])`` alone, so any run can be made again on its own, in any process or on
any machine, and comes out the same. Each run draws, in this order:

* its fault kind, by the weights of the faults mix (`FaultsMix`; default: every kind alike);
* its speed profile: a hold, or (for the kinds that allow it) a run-up through a speed band;
* its instrumentation: probe noise (0.5–3 µm rms), a 1X electrical runout (0–10 µm, any phase), the noise
  seed;
* the fault's severity and onset (after a steady start), in the ranges of `KINDS`, which follow the suite's
  fault scenarios (`rotor_rig.scenarios.SCENARIOS`) and the physics of MODEL.md §16.

The labels are not the draw: they are what the simulation shows (`TruthRecorder.truth`, the ``truth`` of
each run's ``scenario.json``), so a fault too weak to show, or a rub the speed alone causes, is labelled as
it happened. `index_rows` turns the runs' documents into the index table (one row per run).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ConfigError
from .scenarios import Scenario

__all__ = ["KINDS", "DURATION_RANGE_S", "FaultsMix", "DatasetSpec", "draw_run", "draw_scenario", "run_id",
           "index_rows"]

DURATION_RANGE_S = (3.0, 600.0)  # a run's length: a steady start, the fault, time to see it
N_RANGE = (1, 100_000)
NOISE_RANGE_M = (0.5e-6, 3e-6)
RUNOUT_MAX_M = 10e-6
_E05 = (("disk1.eccentricity", 5e-5), ("disk2.eccentricity", 5e-5))  # lightly unbalanced: a near-linear film


def _onset(rng: np.random.Generator, duration_s: float) -> float:
    """A fault's onset: after a third of the run (a steady start), before the last 40 %."""
    return round(float(rng.uniform(duration_s / 3, 0.6 * duration_s)), 3)


def _none(rng: np.random.Generator, duration_s: float) -> tuple[str, tuple, str]:
    rpm = float(rng.uniform(1500.0, 3000.0))
    return f"hold:{rpm:.0f}:{duration_s:g}", _E05, ""


def _unbalance_change(rng: np.random.Generator, duration_s: float) -> tuple[str, tuple, str]:
    rpm, factor, phase = rng.uniform(2000.0, 3500.0), rng.uniform(2.0, 3.0), rng.uniform(0.0, 360.0)
    t = _onset(rng, duration_s)
    return (f"hold:{rpm:.0f}:{duration_s:g}", _E05,
            f"{t:g}:disk2.eccentricity={5e-5 * factor:.4g},{t:g}:disk2.phase_deg={phase:.1f}")


def _preload(rng: np.random.Generator, duration_s: float) -> tuple[str, tuple, str]:
    rpm, force, bearing = rng.uniform(2000.0, 3500.0), rng.uniform(60.0, 150.0), int(rng.integers(1, 3))
    t = _onset(rng, duration_s)
    return f"hold:{rpm:.0f}:{duration_s:g}", _E05, f"{t:g}:bearing{bearing}.preload_n={force:.0f}"


def _crack(rng: np.random.Generator, duration_s: float) -> tuple[str, tuple, str]:
    # Near the crack's 2X resonance (half the first critical, about 1800 rpm), where a breathing crack shows.
    rpm, loss = rng.uniform(1900.0, 2200.0), rng.uniform(0.15, 0.3)
    t = _onset(rng, duration_s)
    return (f"hold:{rpm:.0f}:{duration_s:g}", (*_E05, ("crack.element", 5)),
            f"{t:g}:crack.stiffness_loss={loss:.3f}/1")


def _rub(rng: np.random.Generator, duration_s: float) -> tuple[str, tuple, str]:
    # One-sided partial rub: the stator moved towards the orbit of the default machine (MODEL.md §16.1).
    rpm, offset = rng.uniform(1800.0, 2200.0), rng.uniform(0.42e-3, 0.50e-3)
    t = _onset(rng, duration_s)
    return f"hold:{rpm:.0f}:{duration_s:g}", (), f"{t:g}:stator.offset_x={-offset:.4g}/0.5"


def _gap_closure(rng: np.random.Generator, duration_s: float) -> tuple[str, tuple, str]:
    rpm, gap = rng.uniform(4300.0, 4700.0), rng.uniform(0.28e-3, 0.31e-3)
    t = _onset(rng, duration_s)
    return (f"hold:{rpm:.0f}:{duration_s:g}", (("rub.stiffness", 1e9),), f"{t:g}:rub.clearance={gap:.4g}/1")


#: The fault kinds a dataset draws from: kind -> draw(rng, duration_s) -> (profile, overrides, faults text).
KINDS: dict[str, Callable[[np.random.Generator, float], tuple[str, tuple, str]]] = {
    "none": _none,
    "unbalance_change": _unbalance_change,
    "preload": _preload,
    "crack": _crack,
    "rub": _rub,
    "gap_closure": _gap_closure,
}


@dataclass(frozen=True)
class FaultsMix:
    """Relative weights of the fault kinds (`KINDS`), normalised to probabilities."""

    weights: tuple[tuple[str, float], ...]

    @classmethod
    def default(cls) -> FaultsMix:
        return cls(tuple((k, 1.0) for k in KINDS))

    @classmethod
    def from_mapping(cls, data: Any, where: str = "--faults-mix") -> FaultsMix:
        """From ``{kind: weight}``; an unknown kind, a weight that is not a finite number >= 0, or all
        weights zero is a `ConfigError` naming the entry."""
        if not isinstance(data, Mapping) or not data:
            raise ConfigError(where, type(data).__name__,
                              "a JSON object {kind: weight} over the kinds " + ", ".join(KINDS))
        out = []
        for kind, w in data.items():
            if kind not in KINDS:
                raise ConfigError(f"{where} kind", kind, "one of " + ", ".join(KINDS))
            if isinstance(w, bool) or not isinstance(w, int | float) or not math.isfinite(w) or w < 0:
                raise ConfigError(f"{where} weight of {kind}", w, "a finite number >= 0")
            out.append((kind, float(w)))
        if sum(w for _, w in out) <= 0:
            raise ConfigError(f"{where} weights", dict(out), "at least one weight > 0")
        return cls(tuple(out))

    @classmethod
    def from_file(cls, path: str | Path) -> FaultsMix:
        """Read a JSON file of ``{kind: weight}``."""
        try:
            text = Path(path).read_text(encoding="utf-8")
        except OSError as e:
            raise ConfigError("--faults-mix", str(path), f"a readable JSON file ({e.strerror})") from None
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise ConfigError("--faults-mix", str(path), f"JSON ({e.msg} at line {e.lineno})") from None
        return cls.from_mapping(data)

    def to_dict(self) -> dict[str, float]:
        return dict(self.weights)

    def draw(self, rng: np.random.Generator) -> str:
        kinds = [k for k, _ in self.weights]
        p = np.array([w for _, w in self.weights])
        return kinds[int(rng.choice(len(kinds), p=p / p.sum()))]


@dataclass(frozen=True)
class DatasetSpec:
    """What a dataset is: its size, seed, faults mix and run length."""

    n: int
    seed: int
    mix: FaultsMix
    duration_s: float = 6.0

    def __post_init__(self) -> None:
        if isinstance(self.n, bool) or not isinstance(self.n, int) or not N_RANGE[0] <= self.n <= N_RANGE[1]:
            raise ConfigError("--n", self.n, f"an integer in [{N_RANGE[0]}, {N_RANGE[1]}]")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed < 2**63:
            raise ConfigError("--seed", self.seed, "an integer in [0, 2^63)")
        lo, hi = DURATION_RANGE_S
        if not (isinstance(self.duration_s, int | float) and math.isfinite(self.duration_s)
                and lo <= self.duration_s <= hi):
            raise ConfigError("--duration-s", self.duration_s, f"a run length in [{lo:g}, {hi:g}] s")

    def to_dict(self) -> dict[str, Any]:
        return {"n": self.n, "seed": self.seed, "faults_mix": self.mix.to_dict(),
                "duration_s": self.duration_s}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> DatasetSpec:
        return cls(int(d["n"]), int(d["seed"]), FaultsMix.from_mapping(d["faults_mix"]),
                   float(d["duration_s"]))


def run_id(index: int) -> str:
    return f"run_{index:05d}"


def draw_scenario(spec: DatasetSpec, index: int) -> Scenario:
    """Run ``index`` of the dataset: a function of (seed, index, faults mix, run length) only."""
    return draw_run(spec, index)[1]


def draw_run(spec: DatasetSpec, index: int) -> tuple[str, Scenario]:
    """The fault kind drawn for run ``index`` and the run (`draw_scenario`)."""
    rng = np.random.default_rng([spec.seed, index])
    kind = spec.mix.draw(rng)
    profile, overrides, faults = KINDS[kind](rng, spec.duration_s)
    noise = float(rng.uniform(*NOISE_RANGE_M))
    runout, phase = float(rng.uniform(0.0, RUNOUT_MAX_M)), float(rng.uniform(0.0, 360.0))
    noise_seed = int(rng.integers(0, 2**31 - 1))
    return kind, Scenario(
        name=run_id(index), description=f"dataset seed {spec.seed}, run {index}: {kind}", profile=profile,
        overrides=overrides, noise_m=round(noise, 9), runout_m=(round(runout, 9),),
        runout_phase_deg=(round(phase, 1),), seed=noise_seed, faults=faults,
        expect=() if kind == "none" else (("rub",) if kind in ("rub", "gap_closure") else (kind,)))


def _labels(truth: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Every true episode of a run (rub, lines, sensor, machine faults) as {condition, onset_s, clear_s}."""
    out = []
    for key in ("rub_episodes", "line_episodes", "sensor_episodes", "fault_episodes"):
        for e in truth.get(key, ()):
            if e["condition"] == "line_transient":  # a line that came and went: no condition
                continue
            onset = e.get("onset_s", e.get("start_s"))
            out.append({"condition": e["condition"], "onset_s": onset, "clear_s": e.get("end_s")})
    return sorted(out, key=lambda e: (e["onset_s"], e["condition"]))


def index_rows(docs: Sequence[tuple[int, Mapping[str, Any]]], spec: DatasetSpec) -> dict[str, list]:
    """The index table's columns from each run's ``scenario.json`` document, by run index."""
    cols: dict[str, list] = {k: [] for k in (
        "run_id", "index", "seed", "fault_kind", "profile", "faults", "overrides", "noise_m", "duration_s",
        "conditions", "labels", "bag_path", "scenario_path")}
    for index, doc in sorted(docs, key=lambda d: d[0]):
        sc, truth = doc["scenario"], doc["truth"]
        rid = run_id(index)
        cols["run_id"].append(rid)
        cols["index"].append(index)
        cols["seed"].append(spec.seed)
        cols["fault_kind"].append(draw_run(spec, index)[0])
        cols["profile"].append(sc["profile"])
        cols["faults"].append(sc["faults"])
        cols["overrides"].append(json.dumps(sc["overrides"], sort_keys=True))
        cols["noise_m"].append(float(sc["noise_m"]))
        cols["duration_s"].append(float(sc["duration_s"]))
        cols["conditions"].append(list(truth["conditions"]))
        cols["labels"].append(json.dumps(_labels(truth)))
        cols["bag_path"].append(str(Path("runs") / rid / "bag"))
        cols["scenario_path"].append(str(Path("runs") / rid / "scenario.json"))
    return cols
