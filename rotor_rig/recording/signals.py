"""A recording as plain arrays for an offline detector (`open_recording`, ``rotor_rig.recording.open``): the
probe channels as one contiguous float array with their sample times, the keyphasor instants, the speed and
the machine's design configuration; the ground truth only when asked for, apart.

What a detector gets is what a monitoring system has: signals, pulses, speed and design data. The design
configuration is the recorded machine with every fault key (`rotor_rig.faults.keys`) back at the preset's
value, so it tells nothing of the faults; ``rub.clearance`` is kept, as the nominal stator gap is design
data.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rotor_rig.bag.reader import resolve_bag
from rotor_rig.config import RigConfig, load_config
from rotor_rig.errors import ConfigError, RotorRigError
from rotor_rig.faults import FaultSchedule
from rotor_rig.faults.keys import BUILD_TIME_KEYS, RUNTIME_FAULT_KEYS
from rotor_rig.probes import reading_m

from . import topics
from .reader import schedule_in_force, stream_recording

__all__ = ["ProbeSignals", "TruthSeries", "design_config", "open_recording"]

#: Fault keys the design configuration keeps as recorded (design data, not a fault).
DESIGN_KEYS = ("rub.clearance",)
TRUTH_CHUNK_S = 0.01  # the span of one /rig/ground_truth message (the rig's chunk), stamped at its end


@dataclass(frozen=True)
class TruthSeries:
    """The simulator's ground truth of a recording, per 10-ms chunk (a detector must not read it).

    Attributes
    ----------
    t_s : numpy.ndarray
        Chunk end times (s).
    in_contact : numpy.ndarray of bool
        Any rub contact in the chunk.
    normal_force_n, penetration_m : numpy.ndarray
        The chunk's largest rub normal force (N) and penetration (m).
    fault_schedule : rotor_rig.faults.FaultSchedule
        The faults the simulation applied (start schedule and live commands, at their applied times), as
        the bag's /rig/fault_schedule has them (empty without).
    labels : dict or None
        A scenario's measured truth (``scenario.json``'s ``truth``: rub, line, sensor and fault episodes),
        None for a recording that is not a scenario.
    """

    t_s: np.ndarray
    in_contact: np.ndarray
    normal_force_n: np.ndarray
    penetration_m: np.ndarray
    fault_schedule: FaultSchedule
    labels: dict[str, Any] | None = None


@dataclass(frozen=True)
class ProbeSignals:
    """A recording's probe signals, keyphasor, speed and design data, as arrays.

    Attributes
    ----------
    path : Path
        The bag directory (or ``.mcap`` file) read.
    names : tuple of str
        Channel names, e.g. ``("brg1_x", "brg1_y", ..., "disk2_y")``: plane, then the probe's axis.
    angles_deg : tuple of float
        Each probe's mounting angle (deg, from +x towards +y).
    nodes : tuple of int
        The shaft node each probe looks at.
    fs_hz : float
        Sample rate (Hz).
    t_s : numpy.ndarray
        (n,) sample times (s), uniform at ``1 / fs_hz``.
    data_m : numpy.ndarray
        (channels, n) C-contiguous displacements towards each probe (m), NaN where a block is missing.
    keyphasor_s : numpy.ndarray
        Once-per-revolution pulse instants (s) within the samples' span.
    speed_t_s, speed_rpm : numpy.ndarray
        Speed readings (s, rpm) within the samples' span.
    design : rotor_rig.config.RigConfig
        The machine's design data (the module docstring).
    truth : TruthSeries or None
        The ground truth when opened with ``truth=True``, else None.
    """

    path: Path
    names: tuple[str, ...]
    angles_deg: tuple[float, ...]
    nodes: tuple[int, ...]
    fs_hz: float
    t_s: np.ndarray
    data_m: np.ndarray
    keyphasor_s: np.ndarray
    speed_t_s: np.ndarray
    speed_rpm: np.ndarray
    design: RigConfig
    truth: TruthSeries | None = None

    def channel(self, name: str) -> np.ndarray:
        """One channel's samples (m), a view of `data_m`."""
        try:
            return self.data_m[self.names.index(name)]
        except ValueError:
            raise ConfigError("channel", name, "one of " + ", ".join(self.names)) from None

    @property
    def planes(self) -> tuple[str, ...]:
        """The measurement planes with an x and a y probe (``"disk2"`` of ``disk2_x``, ``disk2_y``)."""
        stems = [n.rsplit("_", 1)[0] for n in self.names if n.endswith("_x")]
        return tuple(p for p in stems if f"{p}_y" in self.names)

    def speed_at(self, t_s: Any) -> Any:
        """The speed (rpm) in force at ``t_s``: the last reading at or before it."""
        i = np.searchsorted(self.speed_t_s, t_s, side="right") - 1
        return self.speed_rpm[np.clip(i, 0, max(len(self.speed_rpm) - 1, 0))]


def design_config(cfg: RigConfig) -> RigConfig:
    """``cfg`` with every fault key but `DESIGN_KEYS` at the preset's value (the module docstring)."""
    preset = load_config()
    back = {}
    for key in (*RUNTIME_FAULT_KEYS, *BUILD_TIME_KEYS):
        if key in DESIGN_KEYS:
            continue
        section, name = key.split(".")
        back[key] = getattr(getattr(preset, section), name)
    return cfg.with_overrides(back)


def _labels(bag: Path) -> dict[str, Any] | None:
    """The ``truth`` of the scenario.json beside a scenario's bag (``<scenario>/bag``), if any."""
    import json

    doc = (bag.parent if bag.is_dir() else bag.parent.parent) / "scenario.json"
    try:
        return dict(json.loads(doc.read_text(encoding="utf-8"))["truth"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _window(value: float | None, name: str) -> float | None:
    if value is None:
        return None
    if not math.isfinite(value) or value < 0:
        raise ConfigError(name, value, "a time >= 0 (s)")
    return float(value)


def open_recording(path: str | os.PathLike[str], *, truth: bool = False, start_s: float | None = None,
                   end_s: float | None = None) -> ProbeSignals:
    """Read a recording (a run directory, a bag directory or an ``.mcap`` file) into `ProbeSignals`.

    Parameters
    ----------
    path : path-like
        The recording.
    truth : bool
        Also read the ground truth (`ProbeSignals.truth`); off by default, as a detector must not see it.
    start_s, end_s : float, optional
        Only the samples (and pulses, speeds) in [start_s, end_s) of the recording's time (s): memory goes
        with the window, not the recording (8 channels at 25.6 kHz are 1.6 MB a second).

    Raises
    ------
    RotorRigError
        No such recording, a damaged file, or no probe blocks in it.
    ConfigError
        A bad window.
    """
    from rotor_rig.bag.rig import bag_config

    t_a, t_b = _window(start_s, "start_s"), _window(end_s, "end_s")
    if t_a is not None and t_b is not None and t_b <= t_a:
        raise ConfigError("end_s", t_b, f"a time > start_s ({t_a} s)")
    lo, hi = -math.inf if t_a is None else t_a, math.inf if t_b is None else t_b
    bag = resolve_bag(path)
    wanted = [topics.PROBES, topics.KEYPHASOR, topics.SPEED]
    if truth:
        wanted += [topics.GROUND_TRUTH, topics.FAULT_SCHEDULE]
    blocks, kp, speed, chunks, schedules = [], [], [], [], []
    for topic, item in stream_recording(bag, wanted):
        if topic == topics.PROBES:
            t0 = item.first_sample_index / item.fs_hz
            if t0 + item.n_samples / item.fs_hz > lo and t0 < hi:
                blocks.append(item)
        elif topic == topics.KEYPHASOR:
            if lo <= item < hi:
                kp.append(item)
        elif topic == topics.SPEED:
            speed.append((item.t_s, item.speed_rpm))
        elif topic == topics.GROUND_TRUTH:
            if lo < item.t_s and item.t_s - TRUTH_CHUNK_S < hi:  # the chunks overlapping the window
                chunks.append((item.t_s, item.in_contact, item.normal_force_n, item.penetration_m))
        else:
            schedules.append(item)
    if not blocks:
        raise RotorRigError(f"no probe blocks in {bag}" + ("" if t_a is None and t_b is None
                                                           else f" within [{t_a}, {t_b}) s"))
    blocks.sort(key=lambda b: b.first_sample_index)
    first = blocks[0]
    fs = float(first.fs_hz)
    k0 = max(first.first_sample_index, -1 if t_a is None else math.ceil(t_a * fs - 1e-9))
    k1 = blocks[-1].first_sample_index + blocks[-1].n_samples
    if t_b is not None:
        k1 = min(k1, math.ceil(t_b * fs - 1e-9))
    data = np.full((len(first.names), k1 - k0), np.nan)
    for b in blocks:
        a = max(b.first_sample_index, k0)
        e = min(b.first_sample_index + b.n_samples, k1)
        if e > a:
            k = b.first_sample_index
            data[:, a - k0:e - k0] = reading_m(b.data, b.units)[:, a - k:e - k]
    speed.sort()
    st = np.array([t for t, _ in speed])
    sv = np.array([v for _, v in speed])
    # Keep the reading in force at the window's start too.
    keep = (st <= k1 / fs) & (st >= (np.max(st[st <= k0 / fs]) if np.any(st <= k0 / fs) else -np.inf))
    truth_series = None
    if truth:
        chunks.sort()
        truth_series = TruthSeries(t_s=np.array([c[0] for c in chunks]),
                                   in_contact=np.array([c[1] for c in chunks], dtype=bool),
                                   normal_force_n=np.array([c[2] for c in chunks]),
                                   penetration_m=np.array([c[3] for c in chunks]),
                                   fault_schedule=schedule_in_force(schedules), labels=_labels(bag))
    return ProbeSignals(path=bag, names=tuple(first.names),
                        angles_deg=tuple(float(a) for a in first.angles_deg),
                        nodes=tuple(int(n) for n in first.nodes), fs_hz=fs,
                        t_s=np.arange(k0, k1) / fs, data_m=np.ascontiguousarray(data),
                        keyphasor_s=np.array(sorted(kp)), speed_t_s=st[keep], speed_rpm=sv[keep],
                        design=design_config(bag_config(bag)), truth=truth_series)
