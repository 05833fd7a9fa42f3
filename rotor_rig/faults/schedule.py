"""`FaultSchedule`: force-law parameters that step or ramp at given simulation times (MODEL.md §16).

The text form, shared by ``--faults``, scenario definitions, fault files and the live ``/rig/fault_command``:

    T:KEY=VALUE[/RAMP_S], ...

At simulation time T (s) the run-time key KEY (`rotor_rig.faults.keys.RUNTIME_FAULT_KEYS`) steps to VALUE,
or ramps linearly to it over RAMP_S seconds from the value in force at T. A later entry for the same key
supersedes, from its own T, a ramp still in progress. A file holds such entries one or more per line;
``#`` starts a comment. Example: ``"6:disk2.eccentricity=1.0e-3,10:rub.clearance=0.30e-3/5"``.

A schedule becomes a list of parameter changes `(t_s, ForceParameters)`: a step is one change, a ramp a
staircase of at most `MAX_RAMP_STEPS` steps at least `RAMP_STEP_S` apart, each holding the ramp's value at
the middle of its interval. The same schedule gives the same changes wherever it is applied (a library run,
a scenario, the rig's simulator node), so a run with faults is reproduced bit for bit from its schedule.
A change at T depends only on the entries at or before T, so an entry added live at T leaves every change
before T as it was.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..config import RigConfig, parse_override
from ..errors import ConfigError
from ..forces.parameters import ForceParameters
from .keys import check_schedulable

if TYPE_CHECKING:
    from ..solver.simulator import Simulator

RAMP_STEP_S = 1e-3
MAX_RAMP_STEPS = 1000
MAX_ENTRIES = 10_000
MAX_TIME_S = 1.0e6  # about 11.6 days of simulated time, beyond any run this rig makes

FAULTS_SYNTAX = "'T:KEY=VALUE[/RAMP_S],...' (e.g. '6:disk2.eccentricity=1e-3,10:rub.clearance=0.3e-3/5')"


@dataclass(frozen=True, slots=True)
class FaultEntry:
    """One scheduled change: at ``t_s``, ``key`` goes to ``value`` (in ``ramp_s`` seconds; 0 = a step)."""

    t_s: float
    key: str
    value: float
    ramp_s: float = 0.0

    def text(self) -> str:
        """The entry in the schedule's text form (``repr`` floats: parsing it back gives the same entry)."""
        ramp = f"/{self.ramp_s!r}" if self.ramp_s > 0 else ""
        return f"{self.t_s!r}:{self.key}={self.value!r}{ramp}"


@dataclass(frozen=True)
class FaultSchedule:
    """Scheduled fault entries, in time order (entries of equal time keep their given order).

    Build one with `parse_faults` (text or file), `FaultSchedule.of` (entries) or `FaultSchedule.empty`.
    Entries are checked against a configuration with `check`.
    """

    entries: tuple[FaultEntry, ...] = ()

    @classmethod
    def empty(cls) -> FaultSchedule:
        return cls(())

    @classmethod
    def of(cls, entries: Iterable[FaultEntry]) -> FaultSchedule:
        ordered = sorted(entries, key=lambda e: e.t_s)  # stable: equal times keep their order
        if len(ordered) > MAX_ENTRIES:
            raise ConfigError("--faults", f"{len(ordered)} entries", f"at most {MAX_ENTRIES} entries")
        return cls(tuple(ordered))

    def __bool__(self) -> bool:
        return bool(self.entries)

    def __len__(self) -> int:
        return len(self.entries)

    def appended(self, entry: FaultEntry) -> FaultSchedule:
        """This schedule plus ``entry`` (a live command), kept in time order."""
        return FaultSchedule.of([*self.entries, entry])

    def text(self) -> str:
        """The schedule in its text form (`parse_faults` reads it back)."""
        return ",".join(e.text() for e in self.entries)

    def check(self, cfg: RigConfig) -> None:
        """Raise `ConfigError` naming the entry's key and its range if an entry cannot apply to ``cfg``."""
        for e in self.entries:
            check_schedulable(e.key, e.value)
            cfg.with_overrides({e.key: e.value})  # the key's own range and unit

    def values_at(self, cfg: RigConfig, t_s: float) -> dict[str, float]:
        """The value of every scheduled key in force at ``t_s`` (ramps by their staircase)."""
        out: dict[str, float] = {}
        for key, steps in self._trajectories(cfg).items():
            v = _get(cfg, key)
            for t, value in steps:
                if t > t_s:
                    break
                v = value
            out[key] = v
        return out

    def changes(self, cfg: RigConfig) -> list[tuple[float, ForceParameters]]:
        """The parameter changes of the schedule on ``cfg``: ``(t_s, ForceParameters)`` in time order."""
        self.check(cfg)
        per_key = self._trajectories(cfg)
        times = sorted({t for steps in per_key.values() for t, _ in steps})
        current = {k: _get(cfg, k) for k in per_key}
        cursor = dict.fromkeys(per_key, 0)
        out = []
        for t in times:
            for key, steps in per_key.items():
                i = cursor[key]
                while i < len(steps) and steps[i][0] <= t:
                    current[key] = steps[i][1]
                    i += 1
                cursor[key] = i
            out.append((t, ForceParameters.from_config(cfg.with_overrides(current))))
        return out

    def parameters_at(self, cfg: RigConfig, t_s: float) -> ForceParameters:
        """The force parameters in force at ``t_s`` (those to start a run at ``t_s`` with)."""
        self.check(cfg)
        return ForceParameters.from_config(cfg.with_overrides(self.values_at(cfg, t_s)))

    def apply(self, sim: Simulator, cfg: RigConfig, from_s: float | None = None) -> int:
        """Put this schedule's changes from ``from_s`` on onto ``sim`` (`Simulator.set_parameters`),
        replacing those it had from then on; return how many.

        Without ``from_s``: the changes after the simulator's next sample time ``sim.t_s`` (a run started
        with `parameters_at` that time). A change the integrator has already passed acts from
        `Simulator.earliest_change_s`. A run given its whole schedule here at the start, and a run whose
        schedule grew live (applied again from each new entry's time, which lies ahead of the integrator),
        make the same changes: the runs are bit-identical.
        """
        earliest = sim.earliest_change_s
        if from_s is None:
            t0 = sim.t_s
            due = [(t, p) for t, p in self.changes(cfg) if t > t0]
            sim.clear_parameter_changes(min([earliest, *(t for t, _ in due)]) if due else earliest)
        else:
            due = [(t, p) for t, p in self.changes(cfg) if t >= from_s]
            # Only from from_s: the changes pending before it (an earlier live entry not reached yet) stay.
            sim.clear_parameter_changes(from_s)
        for t, params in due:
            sim.set_parameters(params, at_s=max(t, earliest))
        return len(due)

    def _trajectories(self, cfg: RigConfig) -> dict[str, list[tuple[float, float]]]:
        """Per key, the (time, value) steps that realise its entries, in time order."""
        per_key: dict[str, list[tuple[float, float]]] = {}
        for e in self.entries:
            steps = per_key.setdefault(e.key, [])
            # The value in force at e.t_s; a ramp in progress is cut at e.t_s.
            start = _get(cfg, e.key)
            for t, v in steps:
                if t > e.t_s:
                    break
                start = v
            steps[:] = [(t, v) for t, v in steps if t < e.t_s]
            steps.extend(_staircase(e, start))
        return per_key


def _staircase(e: FaultEntry, start: float) -> list[tuple[float, float]]:
    """A step, or the ramp from ``start`` as steps holding the ramp's mid-interval value, ending on it."""
    if e.ramp_s <= 0.0:
        return [(e.t_s, e.value)]
    n = min(MAX_RAMP_STEPS, max(1, math.ceil(e.ramp_s / RAMP_STEP_S - 1e-9)))
    dt = e.ramp_s / n
    steps = [(e.t_s + k * dt, start + (e.value - start) * (k + 0.5) / n) for k in range(n)]
    steps.append((e.t_s + e.ramp_s, e.value))
    return steps


def _get(cfg: RigConfig, key: str) -> float:
    section, name = key.split(".")
    return float(getattr(getattr(cfg, section), name))


def parse_entry(text: str, where: str = "--faults") -> FaultEntry:
    """One ``T:KEY=VALUE[/RAMP_S]`` entry; a malformed one is a `ConfigError` naming ``where``."""
    item = text.strip()
    t_text, colon, rest = item.partition(":")
    if not colon:
        raise ConfigError(where, item, f"an entry {FAULTS_SYNTAX}: no 'T:' time")
    t_s = _number(t_text, where, item, "the time T (s)", lo=0.0, hi=MAX_TIME_S)
    try:
        key, value = parse_override(rest)
    except ConfigError:
        raise ConfigError(where, item, f"an entry {FAULTS_SYNTAX}: no 'KEY=VALUE'") from None
    ramp_s = 0.0
    if isinstance(value, str) and "/" in value:
        v_text, _, r_text = value.partition("/")
        value = _number(v_text, key, item, "the value")
        ramp_s = _number(r_text, where, item, "the ramp time RAMP_S (s)", lo=0.0, hi=MAX_TIME_S)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        check_schedulable(key, value)
        raise ConfigError(key, value, "a finite number (a fault value)")
    check_schedulable(key, value)
    return FaultEntry(t_s=t_s, key=key, value=float(value), ramp_s=ramp_s)


def _number(text: str, where: str, item: str, what: str, lo: float | None = None, hi: float | None = None
            ) -> float:
    try:
        x = float(text.strip())
    except ValueError:
        x = math.nan
    if not math.isfinite(x) or (lo is not None and x < lo) or (hi is not None and x > hi):
        rng = f" in [{lo:g}, {hi:g}]" if lo is not None and hi is not None else ""
        raise ConfigError(where, item, f"{what} must be a finite number{rng}")
    return x


def parse_faults(text: str | Path | Sequence[str], where: str = "--faults") -> FaultSchedule:
    """A schedule from its text form, a file of entries (``#`` comments) or a list of either.

    A string that names an existing file is read as one; anything else is the text form. Every problem
    is a `ConfigError` naming ``where`` (or the entry's key) and what is valid.
    """
    texts = [text] if isinstance(text, str | Path) else list(text)
    entries: list[FaultEntry] = []
    for t in texts:
        body, source = str(t), where
        if isinstance(t, Path) or _names_a_file(body):
            path = Path(body)
            try:
                body = path.read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError) as exc:
                raise ConfigError(where, str(path), f"a readable fault file ({exc})") from None
            source = f"{where} {path}"
        elif ":" not in body and body.strip():
            raise ConfigError(where, body[:200], f"an existing fault file, or entries {FAULTS_SYNTAX}")
        for n, line in enumerate(body.splitlines(), 1):
            line = line.split("#", 1)[0]
            for item in line.split(","):
                if item.strip():
                    entries.append(parse_entry(item, source if source == where else f"{source}:{n}"))
    return FaultSchedule.of(entries)


def _names_a_file(text: str) -> bool:
    """Whether ``text`` is the path of an existing file (entries are never: they hold 'T:')."""
    if not text or len(text) > 4096 or "\n" in text:
        return False
    try:
        return Path(text).is_file()
    except OSError:  # e.g. a name too long for the file system
        return False


__all__ = ["FAULTS_SYNTAX", "FaultEntry", "FaultSchedule", "MAX_RAMP_STEPS", "RAMP_STEP_S", "parse_entry",
           "parse_faults"]
