"""`Monitor`: the streaming condition-monitoring engine over probe blocks, keyphasor pulses and speed.

Inputs may arrive interleaved in any order and in any block sizes. The monitor buffers them and analyses a
revolution once its closing keyphasor pulse and all its samples are in, in revolution order, from the
buffered data alone; every time it reports is the data's clock. So the same inputs give the same features
and events whatever the block sizes: live equals offline.

The engine does what every condition needs: it buffers the samples, cuts the revolutions
(`rotor_rig.signal.revolutions`), fits each one per probe (`order_tracking`), checks the sensors
(`sensor_faults`: a fault skips the analysis of the revolutions and planes it touches), measures each X/Y
plane's orbit, keeps its spectrum window (`window`, every ``spectrum_every`` revolutions over the last
``spectrum_revs``) and grades the conditions (`Monitor.status`). Each plane's good revolutions then go to its
detectors (`detectors`): fractional lines and oil whirl, rub, alert / danger levels, resonance on speed
sweeps, chaos at steady speed. A revolution in which every plane was analysed then goes, as one
`rotor_rig.diagnostics.machine.MachineRevolution`, to the machine detectors (given the machine's design
data, `MonitorConfig.design`): unbalance change, preload, crack. A machine condition that changes the
machine's state (an unbalance change, a preload, a crack) makes the other machine detectors and every
plane's rub indicator take their reference again, so one change is not read as another.
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

import numpy as np

from ..probes import ProbeBlock, probe_planes, reading_m
from ..signal.revolutions import RevolutionSpan, SampleBuffer, cut_revolution, first_sample_at_or_after
from .design import DesignData
from .detectors import (
    ChaosDetector,
    CrackDetector,
    Detector,
    LevelsDetector,
    MachineDetector,
    PlaneRevolution,
    PreloadDetector,
    ResonanceDetector,
    RubDetector,
    SubharmonicDetector,
    UnbalanceChangeDetector,
)
from .events import Event, Features, PlaneFeatures, ProbeFeatures
from .levels import Levels, default_levels
from .machine import MachineRevolution, MachineSettings, flattening, vector_noise
from .order_tracking import RevolutionFit, centerline, fit_revolution
from .rub import RubSettings, ellipse_semi_major
from .sensor_faults import MIN_SPEED_RPM, block_gap, keyphasor_interval_fault, nonfinite_channels, speed_fault
from .spectra import orbit_xy
from .window import SpectrumWindow, window_spectrum

__all__ = ["Monitor", "MonitorConfig"]

SEVERITY: Mapping[str, str] = MappingProxyType({
    "rub": "ERROR", "danger": "ERROR", "alert": "WARN", "subharmonic": "WARN", "oil_whirl": "WARN",
    "chaos": "WARN", "resonance": "WARN", "sensor_fault": "WARN", "unbalance_change": "WARN",
    "preload": "WARN", "crack": "ERROR"})
"""Level of each condition while it is active in `Monitor.status` (diagnostic_msgs levels)."""
STATUS_ORDER = ("rub", "alert", "danger", "subharmonic", "oil_whirl", "chaos", "resonance", "sensor_fault")
"""The order of the conditions of a plane in `Monitor.status`."""
MACHINE_STATUS_ORDER = ("unbalance_change", "preload", "crack")
"""The order of the machine conditions (entry ``"machine"`` of `Monitor.status`)."""
STATE_CHANGES = ("unbalance_change", "preload", "crack")
"""Machine conditions after whose raising the other detectors take their reference again."""


@dataclass(frozen=True)
class MonitorConfig:
    """Settings of a `Monitor`.

    Attributes
    ----------
    levels : Mapping[str, Levels]
        Alert / danger levels per plane; planes not named use ``Levels()`` (ISO 20816-2 at the speed).
    rub_gaps : Mapping[str, float]
        Radial gap per plane (m) for the rub indicator's radius signature.
    rub : RubSettings
    spectrum_revs, spectrum_every, points_per_rev : int
        Spectrum window (revolutions), its period (revolutions) and phase-grid points per revolution.
    line_min_amplitude : float
        Smallest line that counts (m).
    line_min_rel_1x : float
        Smallest fractional line relative to the forward 1X line.
    fraction_tol : float
        A line within this of n/m X is fractional (orders).
    whirl_windows, whirl_order_tol : int, float
        Oil whirl: the line's order within ``whirl_order_tol`` over ``whirl_windows`` successive windows.
    subharmonic_n_on, subharmonic_n_off : int
        Windows to raise / clear a fractional-line alarm ...
    subharmonic_every : int
        ... counting every this many spectrum windows (the fractional lines are judged every
        ``spectrum_every × subharmonic_every`` revolutions, oil whirl at every window: a whirl's order must
        hold over ``whirl_windows`` windows, a transient line must not pass as a subharmonic).
    chaos_revs, chaos_every : int
        Poincaré window for the classifier, and how often it runs (revolutions).
    chaos_tol_rel : float
        Period test tolerance relative to the orbit (measured data need more than the simulator's 1e-3).
    chaos_speed_tol : float
        The classifier runs only when the speed varies less than this (relative) over its window.
    chaos_settling : float
        Nor when the mean step between section points in the window's second half is below this fraction of
        the first half's (a transient settling); chaos is raised after two chaotic windows in a row.
    level_n_on, level_n_off : int
        Revolutions to raise / clear an alert or danger.
    min_speed_rpm : float
        Slower revolutions are not analysed (sensor fault "speed").
    keyphasor_latency_s : float
        Keyphasor pulses may arrive this much after the samples before a missing pulse is declared.
    max_gap_s : float
        Longer data gaps reset the sample buffer instead of being filled with NaN.
    resonance_every : int
        Revolutions between resonance searches on a sweep.
    history : int
        Features kept in `Monitor.features`.
    design : DesignData or None
        The machine's design data (bearing clearance and nodes, nominal rub gap, critical speeds); None:
        no machine conditions.
    machine : MachineSettings
        Thresholds of the machine conditions.
    """

    levels: Mapping[str, Levels] = field(default_factory=dict)
    rub_gaps: Mapping[str, float] = field(default_factory=dict)
    rub: RubSettings = field(default_factory=RubSettings)
    spectrum_revs: int = 32
    spectrum_every: int = 4
    points_per_rev: int = 64
    line_min_amplitude: float = 0.5e-6
    line_min_rel_1x: float = 0.05
    fraction_tol: float = 0.01
    whirl_windows: int = 3
    whirl_order_tol: float = 0.01
    subharmonic_n_on: int = 2
    subharmonic_n_off: int = 2
    subharmonic_every: int = 2
    chaos_revs: int = 128
    chaos_every: int = 16
    chaos_tol_rel: float = 0.02
    chaos_speed_tol: float = 0.01
    chaos_settling: float = 0.5
    level_n_on: int = 3
    level_n_off: int = 5
    min_speed_rpm: float = MIN_SPEED_RPM
    keyphasor_latency_s: float = 0.1
    max_gap_s: float = 10.0
    resonance_every: int = 8
    history: int = 100_000
    design: DesignData | None = None
    machine: MachineSettings = field(default_factory=MachineSettings)

    @staticmethod
    def from_rig(cfg: Any = None, **kw: Any) -> MonitorConfig:
        """Defaults for the rig of a `RigConfig` (default: the shipped preset): levels from its clearances,
        the stator gap at the rub plane and its design data (`DesignData.from_config`: never its fault
        parameters); ``kw`` overrides any field."""
        if cfg is None:
            from ..config import load_config

            cfg = load_config()
        gaps = {}
        if cfg.rub.enabled:
            gaps["disk2" if cfg.rub.node == cfg.disk2.node else "disk1"] = float(cfg.rub.clearance)
        base = {"levels": default_levels(cfg), "rub_gaps": gaps, "design": DesignData.from_config(cfg)}
        base.update(kw)
        return MonitorConfig(**base)


def plane_detectors(name: str, mc: MonitorConfig) -> tuple[Detector, ...]:
    """The detectors of plane ``name``, in the order they see each revolution (so events of one revolution
    are recorded in that order)."""
    return (SubharmonicDetector(name, n_on=mc.subharmonic_n_on, n_off=mc.subharmonic_n_off,
                                every=mc.subharmonic_every,
                                whirl_windows=mc.whirl_windows, whirl_order_tol=mc.whirl_order_tol),
            RubDetector(name, mc.rub, mc.rub_gaps.get(name)),
            LevelsDetector(name, mc.levels.get(name, Levels()), n_on=mc.level_n_on, n_off=mc.level_n_off),
            ResonanceDetector(name, every=mc.resonance_every),
            ChaosDetector(name, revs=mc.chaos_revs, every=mc.chaos_every, tol_rel=mc.chaos_tol_rel,
                          speed_tol=mc.chaos_speed_tol, settling=mc.chaos_settling))


def machine_detectors(mc: MonitorConfig) -> tuple[MachineDetector, ...]:
    """The machine detectors, in the order they see each revolution; none without design data."""
    if mc.design is None:
        return ()
    c = mc.design.bearing_clearance_m
    return (UnbalanceChangeDetector(mc.machine, c), PreloadDetector(mc.machine, c),
            CrackDetector(mc.machine, mc.design))


RUB_ALONE = ("radius", "nonsync", "fractional", "reverse")
"""The rub signatures that no other machine condition gives (`rotor_rig.diagnostics.rub`)."""


class _Plane:
    """Per-plane state: the run of good revolutions, the spectrum window, the detectors."""

    def __init__(self, name: str, ix: int, iy: int, mc: MonitorConfig) -> None:
        self.name, self.ix, self.iy = name, ix, iy
        self.centerline, self.flattening = 0j, 0.0  # of the latest good revolution
        self.grids: deque[np.ndarray] = deque(maxlen=mc.spectrum_revs)
        self.count = 0  # consecutive good revolutions
        self.window: SpectrumWindow | None = None
        self.detectors = plane_detectors(name, mc)
        self.rub = next(d for d in self.detectors if isinstance(d, RubDetector))
        self.owner = {c: d for d in self.detectors for c in d.conditions}

    def reset(self) -> None:
        self.grids.clear()
        self.count = 0
        for d in self.detectors:
            d.reset()


class Monitor:
    """Streaming condition monitor; see the module docstring.

    Parameters
    ----------
    config : MonitorConfig, optional
        Default: ``MonitorConfig.from_rig()`` (the shipped preset's clearances).

    Examples
    --------
    >>> m = Monitor()
    >>> m.feed_speed(0.0, 3000.0)
    []
    >>> m.events
    ()
    """

    def __init__(self, config: MonitorConfig | None = None) -> None:
        self.config = MonitorConfig.from_rig() if config is None else config
        self._events: list[Event] = []
        self._open: dict[tuple[str, str], int] = {}
        # (event, active) as events open and close, until `take_changes` hands them out: a live consumer
        # learns what changed without re-scanning every event so far at each input.
        self._changes: list[tuple[Event, bool]] = []
        self._features: deque[Features] = deque(maxlen=self.config.history)
        self._names: tuple[str, ...] | None = None
        self._angles: tuple[float, ...] = ()
        self._fs = 0.0
        self._samples = SampleBuffer(0, 1.0)
        self._next_k: int | None = None  # expected first_sample_index of the next block
        self._kp: list[float] = []
        self._kp_base = 0  # revolution index of _kp[0]
        self._rev = 0  # next revolution to analyse (absolute index)
        self._good_interval: dict[int, float] = {}
        self._speed_t: list[float] = []
        self._speed_v: list[float] = []
        self._planes: dict[str, _Plane] = {}
        self._machine = machine_detectors(self.config)
        self._machine_owner = {c: d for d in self._machine for c in d.conditions}
        design = self.config.design
        self._bearing_nodes = set(design.bearing_nodes) if design is not None else set()
        self._plane_nodes: dict[str, int] = {}
        self._t_first = 0.0
        self._started = False

    # -- inputs -------------------------------------------------------------------------------------------

    def feed_block(self, block: ProbeBlock) -> list[Features]:
        """Add a probe block; returns the features of the revolutions this completes."""
        if self._names is None:
            self._setup(block)
        elif block.names != self._names or block.fs_hz != self._fs:
            self._instant("blocks", block.t0_ns * 1e-9, "block with different channels or rate dropped")
            return self._process()
        data = reading_m(block.data, block.units)
        gap = block_gap(self._next_k, block.first_sample_index)
        if gap < 0:
            self._instant("blocks", block.first_sample_index / self._fs,
                          f"out-of-order or overlapping block ({-gap} samples back) dropped")
            return self._process()
        if gap > 0:
            t_a, t_b = self._next_k / self._fs, block.first_sample_index / self._fs
            self._record(Event(condition="sensor_fault", probe="blocks", onset_s=t_a, clear_s=t_b,
                               value=float(gap), detail=f"gap of {gap} samples in the blocks"), beside=True)
            if gap > self.config.max_gap_s * self._fs:
                self._samples.restart(block.first_sample_index)
            else:
                self._samples.append(np.full((data.shape[0], gap), np.nan))
        elif self._next_k is None:
            self._samples.restart(block.first_sample_index)
        self._samples.append(data)
        self._next_k = block.first_sample_index + block.n_samples
        return self._process()

    def feed_keyphasor(self, t_s: float) -> list[Features]:
        """Add a keyphasor instant (s); returns the features of the revolutions this completes."""
        t = float(t_s)
        if not math.isfinite(t) or (self._kp and t <= self._kp[-1]):
            self._instant("keyphasor", t if math.isfinite(t) else -1.0,
                          "out-of-order keyphasor pulse dropped")
            return []
        self._kp.append(t)
        return self._process()

    def feed_speed(self, t_s: float, speed_rpm: float) -> list[Features]:
        """Add a speed reading (rpm) at ``t_s`` (s): it sets the expected revolution and the low-speed
        fault."""
        t, v = float(t_s), float(speed_rpm)
        if not math.isfinite(t):
            self._instant("speed", -1.0, "speed reading without a finite time dropped")
            return []
        i = bisect.bisect_right(self._speed_t, t)
        self._speed_t.insert(i, t)
        self._speed_v.insert(i, v)
        why = speed_fault(v, self.config.min_speed_rpm)
        if why is not None:
            self._raise_fault("speed", t, why)
        else:
            self._clear_fault("speed", t)
        return self._process()

    # -- outputs ------------------------------------------------------------------------------------------

    @property
    def events(self) -> tuple[Event, ...]:
        """Every event so far, ordered by (onset, condition, where), so the order does not depend on how the
        inputs were interleaved; an active one has ``clear_s`` None."""
        return tuple(sorted(self._events, key=lambda e: (e.onset_s, e.condition, e.probe, e.revolution)))

    def take_changes(self) -> list[tuple[Event, bool]]:
        """The events that opened (``True``) or closed (``False``) since the last call, in `events` order.

        An event that opened and closed in between (an instantaneous sensor fault, say) comes twice, first
        as active. What a live node publishes at each input, in time independent of how many events came
        before.
        """
        out, self._changes = self._changes, []
        out.sort(key=lambda c: (c[0].onset_s, c[0].condition, c[0].probe, c[0].revolution, not c[1]))
        return out

    @property
    def features(self) -> tuple[Features, ...]:
        """The features of the last ``config.history`` analysed revolutions."""
        return tuple(self._features)

    def status(self) -> dict[str, dict[str, dict[str, Any]]]:
        """Per plane (and "keyphasor", "speed", "blocks"), per condition: ``{"level": "OK" | "WARN" |
        "ERROR", "values": {...}}``, the shape of a diagnostic_msgs/DiagnosticArray."""
        out: dict[str, dict[str, dict[str, Any]]] = {}
        for name, p in self._planes.items():
            out[name] = {}
            for cond in STATUS_ORDER:
                if cond == "sensor_fault":
                    active, values = ("sensor_fault", name) in self._open, {}
                else:
                    active, values = p.owner[cond].active(cond), dict(p.owner[cond].values[cond])
                out[name][cond] = {"level": SEVERITY[cond] if active else "OK", "values": values}
        if self._machine:
            out["machine"] = {}
            for cond in MACHINE_STATUS_ORDER:
                d = self._machine_owner[cond]
                active = d.active(cond)
                out["machine"][cond] = {"level": SEVERITY[cond] if active else "OK",
                                        "values": dict(d.values[cond])}
        for src in ("keyphasor", "speed", "blocks"):
            active = ("sensor_fault", src) in self._open
            out[src] = {"sensor_fault": {"level": "WARN" if active else "OK", "values": {}}}
        return out

    # -- internals ----------------------------------------------------------------------------------------

    def _setup(self, block: ProbeBlock) -> None:
        self._names, self._angles, self._fs = block.names, tuple(block.angles_deg), float(block.fs_hz)
        self._t_first = block.first_sample_index / self._fs
        self._samples = SampleBuffer(len(block.names), self._fs, max(4 * block.n_samples, int(2 * self._fs)))
        for plane, ix, iy in probe_planes(block.names):
            self._planes[plane] = _Plane(plane, ix, iy, self.config)
            self._plane_nodes[plane] = int(block.nodes[ix]) if len(block.nodes) > ix else -1

    def _record(self, event: Event, beside: bool = False) -> None:
        """Log an event a detector or a sensor check raised (``clear_s`` None), cleared or reported whole.

        ``beside``: a whole event logged next to any open one of its kind (a dropped input, a gap), not
        closing it.
        """
        key = (event.condition, event.probe)
        if event.clear_s is None:
            self._open[key] = len(self._events)
            self._events.append(event)
            self._changes.append((event, True))
            return
        if key in self._open and not beside:
            self._events[self._open.pop(key)] = event
        else:
            self._events.append(event)
            self._changes.append((event, True))
        self._changes.append((event, False))

    def _instant(self, where: str, t_s: float, detail: str) -> None:
        """A sensor fault over at once (a dropped input), logged beside any fault of ``where`` still open."""
        self._record(Event(condition="sensor_fault", probe=where, onset_s=t_s, clear_s=t_s, detail=detail),
                     beside=True)

    def _raise_fault(self, where: str, t_s: float, detail: str, revolution: int = -1) -> None:
        if ("sensor_fault", where) not in self._open:
            self._record(Event(condition="sensor_fault", probe=where, onset_s=t_s, revolution=revolution,
                               detail=detail))

    def _clear_fault(self, where: str, t_s: float) -> None:
        key = ("sensor_fault", where)
        if key in self._open:
            event = self._events[self._open[key]]
            # A fault dated at a missing pulse's due time can be cleared by a revolution that opened earlier.
            self._record(replace(event, clear_s=max(t_s, event.onset_s)))

    def _speed_at(self, t_s: float) -> float | None:
        i = bisect.bisect_right(self._speed_t, t_s)
        return self._speed_v[i - 1] if i else None

    def _min_speed(self, t_a: float, t_b: float) -> float | None:
        """Lowest speed reading in force over [t_a, t_b] (the one before t_a and those inside)."""
        i = max(bisect.bisect_right(self._speed_t, t_a) - 1, 0)
        j = bisect.bisect_right(self._speed_t, t_b)
        return min(self._speed_v[i:j]) if j > i else None

    def _expected_period(self, t_s: float, rev: int) -> float | None:
        v = self._speed_at(t_s)
        if v is not None and v > 0:
            return 60.0 / v
        if v is not None:
            return None  # stopped: no pulse expected
        return self._good_interval.get(rev - 1)

    def _process(self) -> list[Features]:
        out: list[Features] = []
        if self._names is None:
            return out
        fs, end_k = self._fs, self._samples.end
        while True:
            i = self._rev - self._kp_base
            if i + 1 >= len(self._kp):
                self._keyphasor_timeout(i, end_k)
                break
            span = RevolutionSpan.between(self._kp[i], self._kp[i + 1], fs)
            if span.cut_stop > end_k:
                break  # samples not all in yet
            f = self._revolution(i, span)
            if f is not None:
                out.append(f)
                self._features.append(f)
            self._rev += 1
        # Keep what the next revolution needs: from the sample before its opening pulse.
        i = self._rev - self._kp_base
        if i > 2:
            del self._kp[:i - 1]
            self._kp_base += i - 1
            for r in [r for r in self._good_interval if r < self._rev - 2]:
                del self._good_interval[r]
        if self._kp and self._rev - self._kp_base < len(self._kp):
            t_keep = self._kp[self._rev - self._kp_base]
            self._samples.forget_before(max(self._samples.start, first_sample_at_or_after(t_keep, fs) - 2))
        else:  # no pulse yet: keep what a late first pulse may still open
            t_keep = (end_k - 1) / fs - 2 * self.config.keyphasor_latency_s - 1.0
            self._samples.forget_before(max(self._samples.start, math.floor(t_keep * fs)))
        j = bisect.bisect_left(self._speed_t, t_keep - 10.0) - 1  # speed readings: keep the one in force
        if j > 1000:
            del self._speed_t[:j], self._speed_v[:j]
        return out

    def _keyphasor_timeout(self, i: int, end_k: int) -> None:
        """No closing pulse yet: declare it lost once the samples are past 1.5 expected revolutions."""
        if ("sensor_fault", "keyphasor") in self._open:
            return
        t_end = (end_k - 1) / self._fs
        t_last = self._kp[i] if 0 <= i < len(self._kp) else self._t_first
        exp = self._expected_period(t_last, self._rev)
        low = self._min_speed(t_last, t_end)
        if exp is None or (low is not None and low < self.config.min_speed_rpm):
            return  # no pulse expected, or the machine stopped (a speed fault of its own)
        onset = t_last + 1.5 * exp
        if t_end > onset + self.config.keyphasor_latency_s:
            self._raise_fault("keyphasor", onset, "no keyphasor pulse for 1.5 expected revolutions",
                              self._rev)

    def _revolution(self, i: int, span: RevolutionSpan) -> Features | None:
        mc, rev = self.config, self._rev
        t_open, t_close = span.t_open_s, span.t_close_s
        period = t_close - t_open
        exp = self._expected_period(t_open, rev)
        why = keyphasor_interval_fault(period, exp)
        slow = speed_fault(self._min_speed(t_open, t_close), mc.min_speed_rpm) or speed_fault(
            60.0 / period, mc.min_speed_rpm)
        if why is not None:
            onset = t_open + 1.5 * exp if period > exp else t_open
            self._raise_fault("keyphasor", onset, why, rev)
        if why is not None or slow is not None:
            for p in self._planes.values():
                p.reset()
            self._reset_machine()
            return None
        self._clear_fault("keyphasor", t_open)
        self._good_interval[rev] = period
        if span.cut_start < self._samples.start:
            if not self._started:
                return None  # before the analysis began (the first samples or pulses): nothing to report
            for p in self._planes.values():
                self._raise_fault(p.name, t_open, "no samples for the revolution", rev)
                p.reset()
            self._reset_machine()
            return None
        self._started = True
        t_prev = self._kp[i - 1] if i >= 1 and (rev - 1) in self._good_interval else None
        cut = cut_revolution(self._samples, span, t_prev)
        x, phase = cut.data, cut.phase_rad
        bad = nonfinite_channels(x)
        fit = fit_revolution(np.where(bad[:, None], 0.0, cut.inner), cut.inner_phase_rad)
        probes: dict[str, ProbeFeatures] = {}
        for c, name in enumerate(self._names):
            if not bad[c]:
                probes[name] = ProbeFeatures(
                    amp_1x=float(fit.amp[c, 0]), phase_1x_deg=float(fit.phase_deg[c, 0]),
                    amp_2x=float(fit.amp[c, 1]), phase_2x_deg=float(fit.phase_deg[c, 1]),
                    pp=float(fit.pp[c]), dc=float(fit.dc[c]))
        planes: dict[str, PlaneFeatures] = {}
        lines: dict[str, tuple] = {}
        rpm = 60.0 / period
        for p in self._planes.values():
            if bad[p.ix] or bad[p.iy]:
                self._raise_fault(p.name, t_open, "non-finite or missing samples", rev)
                p.reset()
                continue
            self._clear_fault(p.name, t_open)
            pair = slice(p.ix, p.ix + 2) if p.iy == p.ix + 1 else [p.ix, p.iy]  # a view when adjacent
            planes[p.name] = self._plane(p, fit.rows(p.ix, p.iy), x[pair], cut.inner[pair], phase, rpm,
                                         t_open, rev)
            lines[p.name] = () if p.window is None else p.window.lines
        if len(planes) == len(self._planes):
            noise = vector_noise(fit.residual_rms, cut.inner.shape[1])
            self._machine_revolution(fit, noise, rpm, t_open, rev)
        else:
            self._reset_machine()
        return Features(revolution=rev, t_start_s=t_open, t_end_s=t_close, speed_rpm=rpm,
                        probes=MappingProxyType(probes), planes=MappingProxyType(planes),
                        lines=MappingProxyType(lines))

    def _plane(self, p: _Plane, fit: RevolutionFit, x: np.ndarray, inner: np.ndarray, phase: np.ndarray,
               rpm: float, t_open: float, rev: int) -> PlaneFeatures:
        """Measure one good revolution of a plane (``fit``, ``x``, ``inner``: its X and Y rows) and run its
        detectors."""
        mc = self.config
        ax, ay = self._angles[p.ix], self._angles[p.iy]
        ox, oy = orbit_xy(inner[0], inner[1], ax, ay)
        cx, cy = centerline(float(fit.dc[0]), float(fit.dc[1]), ax, ay)
        max_r = float(np.sqrt(np.max(ox * ox + oy * oy)))
        r_c = float(np.sqrt(np.max((ox - cx) ** 2 + (oy - cy) ** 2)))
        vx, vy = orbit_xy(fit.vector[0, 0], fit.vector[1, 0], ax, ay)
        semi = ellipse_semi_major(complex(vx), complex(vy))
        p.centerline, p.flattening = complex(cx, cy), flattening(complex(vx), complex(vy))
        grid_phase = 2 * np.pi * np.arange(mc.points_per_rev + 1) / mc.points_per_rev
        grid = np.vstack([np.interp(grid_phase, phase, x[0]), np.interp(grid_phase, phase, x[1])])
        p.grids.append(grid)
        p.count += 1
        gx, gy = orbit_xy(grid[0, 0], grid[1, 0], ax, ay)
        new_window = p.count >= mc.spectrum_revs and p.count % mc.spectrum_every == 0
        if new_window:
            p.window = window_spectrum(p.grids, ax, ay, points_per_rev=mc.points_per_rev,
                                       line_min_amplitude=mc.line_min_amplitude,
                                       line_min_rel_1x=mc.line_min_rel_1x, fraction_tol=mc.fraction_tol)
        revolution = PlaneRevolution(plane=p.name, revolution=rev, t_open_s=t_open, speed_rpm=rpm, fit=fit,
                                     max_radius=max_r, orbit_extent=2 * r_c,
                                     shape_ratio=r_c / semi if semi > 0 else 1.0,
                                     section_point=np.array([gx, gy]), good_revolutions=p.count,
                                     window=p.window, new_window=new_window)
        for detector in p.detectors:
            for event in detector.update(revolution):
                self._record(event)
        return PlaneFeatures(centerline_x=cx, centerline_y=cy, max_radius=max_r, rub_score=p.rub.score)

    def _machine_revolution(self, fit: RevolutionFit, noise: np.ndarray, rpm: float, t_open: float,
                            rev: int) -> None:
        """Run the machine detectors on a revolution in which every plane was analysed."""
        if not self._machine:
            return
        planes = list(self._planes.values())
        chans = [c for p in planes for c in (p.ix, p.iy)]
        evidence = [max(p.rub.values["rub"].get(k, 0.0) for k in RUB_ALONE) for p in planes]
        mr = MachineRevolution(
            revolution=rev, t_open_s=t_open, speed_rpm=rpm, probes=tuple(self._names[c] for c in chans),
            v1=fit.vector[chans, 0].copy(), v2=fit.vector[chans, 1].copy(), noise=noise[chans].copy(),
            planes=tuple(p.name for p in planes),
            bearing=np.array([self._plane_nodes.get(p.name) in self._bearing_nodes for p in planes]),
            axial_m=np.array([self.config.design.axial_m(self._plane_nodes.get(p.name, 1)) for p in planes]),
            centerline=np.array([p.centerline for p in planes]),
            flattening=np.array([p.flattening for p in planes]),
            amp_2x=np.array([max(fit.amp[p.ix, 1], fit.amp[p.iy, 1]) for p in planes]),
            rub_evidence=float(max(evidence)), rub_active=any(p.rub.latch.active for p in planes))
        for detector in self._machine:
            for event in detector.update(mr):
                self._record(event)
                if event.condition in STATE_CHANGES and (event.clear_s is None
                                                         or event.condition == "unbalance_change"):
                    self._rebaseline(detector)

    def _rebaseline(self, source: MachineDetector) -> None:
        """A machine condition changed the state: the others, and every rub indicator, start again."""
        for d in self._machine:
            if d is not source:
                d.rebaseline()
        for p in self._planes.values():
            p.rub.rebaseline()

    def _reset_machine(self) -> None:
        for d in self._machine:
            d.reset()
