"""Events as JSON: the schema of ``rotor-rig diagnose --json``, written and read back, and events files of
any detector for ``rotor-rig score --events``.

One event is an object with ``condition`` (one of `CONDITIONS`), ``onset_s`` (s), ``clear_s`` (s, null while
still active at the end), ``probe`` (where: a plane such as ``"disk2"``, ``"machine"``, ``"keyphasor"``) and,
optionally, ``order``, ``value``, ``revolution`` and ``detail``; other fields are ignored. An events file is
either one JSON document keyed by run name (a scenario's name, or a bag directory's name), each value a list
of events, or JSON Lines, one event per line with a ``run`` field naming its run. A malformed file or event
is a `ConfigError` naming the file and the entry (line, or run and position).
"""

from __future__ import annotations

import json
import math
import numbers
import os
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from .events import CONDITIONS, Event

__all__ = ["event_from_json", "event_to_json", "json_number", "read_events_file"]

PARAM = "--events"


def json_number(v: float | None) -> float | None:
    """A number for JSON: None for None and for NaN or an infinity."""
    return None if v is None or not math.isfinite(v) else float(v)


def event_to_json(e: Event) -> dict[str, Any]:
    """One `Event` as JSON: every field of ``ConditionEvent`` but ``active`` (NaN and None as null)."""
    return {"condition": e.condition, "onset_s": e.onset_s, "clear_s": json_number(e.clear_s),
            "order": json_number(e.order), "probe": e.probe, "revolution": int(e.revolution),
            "value": json_number(e.value), "detail": e.detail}


def _number(d: dict[str, Any], key: str, where: str, param: str, *, optional: bool) -> float | None:
    v = d.get(key)
    if v is None and optional:
        return None
    if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
        what = "a finite number (s)" if key.endswith("_s") else "a finite number"
        raise ConfigError(param, f"{where}: {key} = {v!r}", what + (" or null" if optional else ""))
    return float(v)


def event_from_json(d: Any, where: str, param: str = PARAM) -> Event:
    """The `Event` of one JSON object; ``where`` names it in the error (file and entry), ``param`` the input
    it came by (``--events``)."""
    if not isinstance(d, dict):
        raise ConfigError(param, f"{where}: {d!r}",
                          "an event object {condition, onset_s, clear_s, probe, ...}")
    for key in ("condition", "onset_s", "clear_s", "probe"):
        if key not in d:
            raise ConfigError(param, where, f"an event with {key!r} (condition, onset_s, clear_s, probe)")
    condition = d["condition"]
    if condition not in CONDITIONS:
        raise ConfigError(param, f"{where}: condition {condition!r}", "one of " + ", ".join(CONDITIONS))
    probe = d["probe"]
    if not isinstance(probe, str) or not probe:
        raise ConfigError(param, f"{where}: probe = {probe!r}", "a name (a plane such as 'disk2', 'machine', "
                          "'keyphasor')")
    onset = _number(d, "onset_s", where, param, optional=False)
    clear = _number(d, "clear_s", where, param, optional=True)
    if clear is not None and clear < onset:
        raise ConfigError(param, f"{where}: clear_s = {clear!r}", f"null or >= onset_s ({onset!r})")
    revolution = d.get("revolution", -1)
    if revolution is None:
        revolution = -1
    if isinstance(revolution, bool) or not isinstance(revolution, numbers.Integral):
        raise ConfigError(param, f"{where}: revolution = {revolution!r}", "an integer (-1: none)")
    detail = d.get("detail", "")
    return Event(condition=condition, probe=probe, onset_s=onset, clear_s=clear,
                 order=_number(d, "order", where, param, optional=True), revolution=int(revolution),
                 value=_number(d, "value", where, param, optional=True),
                 detail="" if detail is None else str(detail))


def read_events_file(path: str | os.PathLike[str]) -> dict[str, list[Event]]:
    """Events per run from ``path``: a JSON document keyed by run name, or JSON Lines with a ``run`` field.

    Runs keep the file's order; the events of a run, the order they come in.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(PARAM, str(p), f"a readable events file ({' '.join(str(e).split())})") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError:
        doc = None
    if doc is not None:
        if not isinstance(doc, dict):
            raise ConfigError(PARAM, str(p), "a JSON object keyed by run name (each a list of events), or "
                              "JSON Lines with a 'run' field")
        out: dict[str, list[Event]] = {}
        for run, events in doc.items():
            if not isinstance(events, list):
                raise ConfigError(PARAM, f"{p}: run {run!r}", "a list of events")
            out[run] = [event_from_json(d, f"{p}: run {run!r} event {i + 1}") for i, d in enumerate(events)]
        return out
    out = {}
    for i, line in enumerate(text.splitlines()):
        if not line.strip():
            continue
        where = f"{p} line {i + 1}"
        try:
            d = json.loads(line)
        except json.JSONDecodeError as e:
            raise ConfigError(PARAM, where, f"one JSON object per line ({e.msg})") from None
        run = d.get("run") if isinstance(d, dict) else None
        if not isinstance(run, str) or not run:
            raise ConfigError(PARAM, where, "an event with a 'run' field naming its run")
        out.setdefault(run, []).append(event_from_json(d, where))
    return out
