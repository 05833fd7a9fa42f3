"""A rig recording as tables for pandas, MATLAB and the like (``rotor-rig export``), read in one streaming
pass in constant memory.

Tables and their columns (SI, non-SI units suffixed):

* ``probes``: ``t_s`` and one column per channel, displacement towards the probe, ``<channel>_m``
  (``disk2_x_m``); with ``volts`` also the probe's gap voltage ``<channel>_v`` (API 670: -10 V + 7.87 V/mm);
  one row per sample, in sample order (a lost block is a jump in ``t_s``);
* ``keyphasor``: ``t_s``, the once-per-revolution pulses;
* ``speed``: ``t_s``, ``speed_rpm``;
* ``events``: the ConditionEvent messages (any detector's on /rig/diagnostics/events): ``t_s`` (the
  message's stamp), ``condition``, ``probe``, ``active``, ``onset_s``, ``clear_s``, ``order``, ``value``,
  ``revolution``, ``detail`` (NaN where there is none);
* ``ground_truth``: per 10-ms chunk, ``t_s`` (its end), ``in_contact``, ``normal_force_n``,
  ``penetration_m``.

Formats (`rotor_rig.export.sinks`): ``parquet`` and ``csv`` write a directory with a file per table; ``npz``
and ``mat`` one file with ``<table>_<column>`` arrays / variables. ``start_s`` / ``end_s`` keep the rows in
[start, end) of the recording's time.
"""

from __future__ import annotations

import heapq
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..probes import GAP_VOLTS, SENSITIVITY_V_PER_M, reading_m
from ..recording import stream_recording, topics
from .sinks import open_sink

__all__ = ["COLUMNS", "FORMATS", "TABLES", "export_recording", "table_names"]

FORMATS = ("npz", "parquet", "csv", "mat")
#: Table name -> the topic it comes from.
TABLES = {"probes": topics.PROBES, "keyphasor": topics.KEYPHASOR, "speed": topics.SPEED,
          "events": topics.EVENTS, "ground_truth": topics.GROUND_TRUTH}
#: The columns of the tables other than probes (whose columns are its channels), with their types.
COLUMNS: dict[str, dict[str, str]] = {
    "keyphasor": {"t_s": "f8"},
    "speed": {"t_s": "f8", "speed_rpm": "f8"},
    "events": {"t_s": "f8", "condition": "U", "probe": "U", "active": "?", "onset_s": "f8", "clear_s": "f8",
               "order": "f8", "value": "f8", "revolution": "i8", "detail": "U"},
    "ground_truth": {"t_s": "f8", "in_contact": "?", "normal_force_n": "f8", "penetration_m": "f8"},
}
REORDER_BLOCKS = 64  # probe blocks held to put late-logged ones back in sample order
BATCH_ROWS = 4096  # rows of the small tables per batch


def _nan(v: float | None) -> float:
    return math.nan if v is None else float(v)


def table_names(wanted: list[str] | None) -> list[str]:
    """The tables of ``wanted`` (table names or their topics), all by default; `ConfigError` on another."""
    if not wanted:
        return list(TABLES)
    by_topic = {t: n for n, t in TABLES.items()}
    out = []
    for w in wanted:
        name = by_topic.get(w, w)
        if name not in TABLES:
            raise ConfigError("--topics", w, "tables or topics among " + ", ".join(
                f"{n} ({t})" for n, t in TABLES.items()))
        if name not in out:
            out.append(name)
    return out


def _time(value: float | None, flag: str) -> float | None:
    if value is not None and not (math.isfinite(value) and value >= 0):
        raise ConfigError(flag, value, "a time >= 0 (s) of the recording")
    return value


class _Batches:
    """Rows of the small tables gathered into batches for the sink."""

    def __init__(self, sink: Any) -> None:
        self.sink = sink
        self.rows: dict[str, list[tuple]] = {}
        self.counts: dict[str, int] = {}

    def add(self, table: str, row: tuple) -> None:
        rows = self.rows.setdefault(table, [])
        rows.append(row)
        if len(rows) >= BATCH_ROWS:
            self.flush(table)

    def flush(self, table: str) -> None:
        rows = self.rows.pop(table, [])
        if not rows:
            return
        cols = list(zip(*rows, strict=True))
        self.sink.write(table, {name: np.array(col, dtype=dt) for (name, dt), col in
                                zip(COLUMNS[table].items(), cols, strict=True)})
        self.counts[table] = self.counts.get(table, 0) + len(rows)

    def empty(self, table: str) -> None:
        """A table without rows still gets its columns."""
        self.sink.write(table, {name: np.empty(0, dtype=dt) for name, dt in COLUMNS[table].items()})


def export_recording(path: str | os.PathLike[str], out: str | os.PathLike[str], fmt: str, *,
                     tables: list[str] | None = None, start_s: float | None = None,
                     end_s: float | None = None, volts: bool = False) -> dict[str, int]:
    """Export a recording (a run directory, a bag directory or an ``.mcap`` file); the rows per table.

    Raises
    ------
    ConfigError
        An unknown format or table, or a bad time window.
    RotorRigError
        No such recording, or a damaged one (what was exported before the damage is removed).
    """
    if fmt not in FORMATS:
        raise ConfigError("--format", fmt, "one of " + ", ".join(FORMATS))
    names = table_names(tables)
    lo = _time(start_s, "--start")
    hi = _time(end_s, "--end")
    if lo is not None and hi is not None and hi <= lo:
        raise ConfigError("--end", hi, f"a time after --start ({lo} s)")
    lo_t, hi_t = (-math.inf if lo is None else lo), (math.inf if hi is None else hi)
    sink = open_sink(fmt, Path(out))
    batches = _Batches(sink)
    held: list[tuple[int, int, Any]] = []  # (first sample index, arrival, block): a reordering window
    n_probe_rows = 0

    def emit(block: Any) -> None:
        nonlocal n_probe_rows
        fs = block.fs_hz
        k = block.first_sample_index + np.arange(block.n_samples)
        t = k / fs
        keep = (t >= lo_t) & (t < hi_t)
        if not keep.any():
            return
        d = reading_m(block.data, block.units)[:, keep]
        cols = {"t_s": t[keep]}
        for i, ch in enumerate(block.names):
            cols[f"{ch}_m"] = d[i]
        if volts:
            for i, ch in enumerate(block.names):
                cols[f"{ch}_v"] = GAP_VOLTS + SENSITIVITY_V_PER_M * d[i]
        sink.write("probes", cols)
        n_probe_rows += int(keep.sum())

    try:
        for n, (topic, item) in enumerate(stream_recording(path, [TABLES[t] for t in names])):
            if topic == topics.PROBES:
                heapq.heappush(held, (item.first_sample_index, n, item))
                if len(held) > REORDER_BLOCKS:
                    emit(heapq.heappop(held)[2])
            elif topic == topics.KEYPHASOR:
                if lo_t <= item < hi_t:
                    batches.add("keyphasor", (float(item),))
            elif topic == topics.SPEED:
                if lo_t <= item.t_s < hi_t:
                    batches.add("speed", (item.t_s, item.speed_rpm))
            elif topic == topics.GROUND_TRUTH:
                if lo_t <= item.t_s < hi_t:
                    batches.add("ground_truth", (item.t_s, bool(item.in_contact), item.normal_force_n,
                                                 item.penetration_m))
            elif topic == topics.EVENTS:
                e = item.event
                t = e.onset_s if item.active or e.clear_s is None else e.clear_s
                if lo_t <= t < hi_t:
                    batches.add("events", (t, e.condition, e.probe, bool(item.active), e.onset_s,
                                           _nan(e.clear_s), _nan(e.order), _nan(e.value), int(e.revolution),
                                           e.detail))
        while held:
            emit(heapq.heappop(held)[2])
        for table in list(batches.rows):
            batches.flush(table)
        for table in names:
            if table != "probes" and not batches.counts.get(table):
                batches.empty(table)
        if "probes" in names and not n_probe_rows:
            sink.write("probes", {"t_s": np.empty(0)})
        sink.close()
    except BaseException:
        sink.abort()
        raise
    counts = {t: 0 for t in names}
    counts.update(batches.counts)
    if "probes" in counts:
        counts["probes"] = n_probe_rows
    return counts
