"""`Monitor`: the streaming condition-monitoring engine over probe blocks, keyphasor pulses and speed.

Inputs may arrive interleaved in any order and in any block sizes. The monitor buffers them and analyses a
revolution once its closing keyphasor pulse and all its samples are in, in revolution order, from the
buffered data alone; every time it reports is the data's clock. So the same inputs give the same features
and events whatever the block sizes: live equals offline.

Per revolution it runs, per probe, the synchronous fit (`order_tracking`); per X/Y plane the centerline,
the orbit, the levels (`levels`) and the rub score (`rub`); every ``spectrum_every`` revolutions, per plane, a
full spectrum over the last ``spectrum_revs`` revolutions (`spectra`) for the fractional lines and oil whirl
(`subharmonic`); on speed sweeps the 1X resonance (`resonance`); at steady speed, over the last
``chaos_revs`` once-per-revolution points, the motion classifier `rotor_rig.classify.classify` (chaos).
A sensor fault (`sensor_faults`) skips the analysis of the revolutions and planes it touches.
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

from ..classify import classify
from ..probes import GAP_VOLTS, SENSITIVITY_V_PER_M, ProbeBlock
from ..signal.spectrum import full_spectrum
from .events import Event, Features, Latch, PlaneFeatures, ProbeFeatures
from .levels import Levels, default_levels
from .order_tracking import centerline, fit_revolution, revolution_phase
from .resonance import find_resonance
from .rub import RubBaseline, RubSettings, ellipse_semi_major, rub_score
from .sensor_faults import MIN_SPEED_RPM, block_gap, keyphasor_interval_fault, nonfinite_channels, speed_fault
from .spectra import Line, find_lines, orbit_xy
from .subharmonic import WhirlTracker, fractional_lines, whirl_candidate

__all__ = ["Monitor", "MonitorConfig"]

_HF_FROM = 5  # harmonics above 5X count as impact / high-frequency content (index 5 = 6X)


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
        Windows to raise / clear a fractional-line alarm.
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
    """

    levels: Mapping[str, Levels] = field(default_factory=dict)
    rub_gaps: Mapping[str, float] = field(default_factory=dict)
    rub: RubSettings = field(default_factory=RubSettings)
    spectrum_revs: int = 32
    spectrum_every: int = 8
    points_per_rev: int = 64
    line_min_amplitude: float = 0.5e-6
    line_min_rel_1x: float = 0.05
    fraction_tol: float = 0.01
    whirl_windows: int = 3
    whirl_order_tol: float = 0.01
    subharmonic_n_on: int = 2
    subharmonic_n_off: int = 2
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

    @staticmethod
    def from_rig(cfg: Any = None, **kw: Any) -> MonitorConfig:
        """Defaults for the rig of a `RigConfig` (default: the shipped preset): levels from its clearances
        and the stator gap at the rub plane; ``kw`` overrides any field."""
        if cfg is None:
            from ..config import load_config

            cfg = load_config()
        gaps = {}
        if cfg.rub.enabled:
            gaps["disk2" if cfg.rub.node == cfg.disk2.node else "disk1"] = float(cfg.rub.clearance)
        base = {"levels": default_levels(cfg), "rub_gaps": gaps}
        base.update(kw)
        return MonitorConfig(**base)


def _amp_at(orders: np.ndarray, amp: np.ndarray, order: float) -> float:
    """Largest bin within one bin of ``order`` in a spectrum."""
    step = orders[1] - orders[0]
    k = int(np.clip(np.searchsorted(orders, order), 1, len(orders) - 2))
    return float(amp[k - 1:k + 2].max()) if abs(orders[k] - order) <= 2 * step else 0.0


class _Plane:
    """Per-plane state: continuity buffers, latches, trackers."""

    def __init__(self, name: str, ix: int, iy: int, mc: MonitorConfig) -> None:
        self.name, self.ix, self.iy = name, ix, iy
        self.grids: deque[np.ndarray] = deque(maxlen=mc.spectrum_revs)
        self.points: deque[np.ndarray] = deque(maxlen=mc.chaos_revs)
        self.speeds: deque[float] = deque(maxlen=mc.chaos_revs)
        self.extent: deque[float] = deque(maxlen=mc.chaos_revs)
        self.count = 0  # consecutive good revolutions
        self.lines: tuple[Line, ...] = ()
        self.frac_amp = 0.0
        self.reverse_amp = 0.0
        self.line_power = 0.0  # Σ A² of the low-order (< 2X) non-harmonic lines of the latest window
        self.whirl = WhirlTracker(mc.whirl_windows, mc.whirl_order_tol)
        self.baseline = RubBaseline(mc.rub)
        self.sweep: list[tuple[float, float, float, float, int]] = []
        self.sweep_dir = 0
        self.reported: list[float] = []
        self.latch = {
            "rub": Latch("rub", name, mc.rub.n_on, mc.rub.n_off),
            "alert": Latch("alert", name, mc.level_n_on, mc.level_n_off),
            "danger": Latch("danger", name, mc.level_n_on, mc.level_n_off),
            "subharmonic": Latch("subharmonic", name, mc.subharmonic_n_on, mc.subharmonic_n_off),
            "oil_whirl": Latch("oil_whirl", name, 1, mc.subharmonic_n_off),
            "chaos": Latch("chaos", name, 2, 2),
        }
        self.values: dict[str, dict[str, float]] = {k: {} for k in (*self.latch, "resonance", "sensor_fault")}

    def reset(self) -> None:
        self.grids.clear()
        self.points.clear()
        self.speeds.clear()
        self.extent.clear()
        self.count = 0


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
        self._features: deque[Features] = deque(maxlen=self.config.history)
        self._names: tuple[str, ...] | None = None
        self._angles: tuple[float, ...] = ()
        self._fs = 0.0
        self._data = np.empty((0, 0))
        self._k0 = 0  # absolute index of column 0 of _data
        self._n = 0  # valid columns
        self._next_k: int | None = None  # expected first_sample_index of the next block
        self._kp: list[float] = []
        self._kp_base = 0  # revolution index of _kp[0]
        self._rev = 0  # next revolution to analyse (absolute index)
        self._good_interval: dict[int, float] = {}
        self._speed_t: list[float] = []
        self._speed_v: list[float] = []
        self._planes: dict[str, _Plane] = {}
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
        data = np.asarray(block.data, dtype=float)
        if block.units == "V":
            data = (data - GAP_VOLTS) / SENSITIVITY_V_PER_M
        gap = block_gap(self._next_k, block.first_sample_index)
        if gap < 0:
            self._instant("blocks", block.first_sample_index / self._fs,
                          f"out-of-order or overlapping block ({-gap} samples back) dropped")
            return self._process()
        if gap > 0:
            t_a, t_b = self._next_k / self._fs, block.first_sample_index / self._fs
            self._events.append(Event("sensor_fault", "blocks", t_a, t_b, None, -1, float(gap),
                                      f"gap of {gap} samples in the blocks"))
            if gap > self.config.max_gap_s * self._fs:
                self._k0, self._n = block.first_sample_index, 0
            else:
                self._append(np.full((data.shape[0], gap), np.nan))
        elif self._next_k is None:
            self._k0 = block.first_sample_index
        self._append(data)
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

    @property
    def features(self) -> tuple[Features, ...]:
        """The features of the last ``config.history`` analysed revolutions."""
        return tuple(self._features)

    def status(self) -> dict[str, dict[str, dict[str, Any]]]:
        """Per plane (and "keyphasor", "speed", "blocks"), per condition: ``{"level": "OK" | "WARN" |
        "ERROR", "values": {...}}``, the shape of a diagnostic_msgs/DiagnosticArray."""
        severity = {"rub": "ERROR", "danger": "ERROR", "alert": "WARN", "subharmonic": "WARN",
                    "oil_whirl": "WARN", "chaos": "WARN", "resonance": "WARN", "sensor_fault": "WARN"}
        out: dict[str, dict[str, dict[str, Any]]] = {}
        for name, p in self._planes.items():
            out[name] = {}
            for cond in (*p.latch, "resonance", "sensor_fault"):
                active = p.latch[cond].active if cond in p.latch else (("sensor_fault", name) in self._open
                                                                         and cond == "sensor_fault")
                out[name][cond] = {"level": severity[cond] if active else "OK",
                                   "values": dict(p.values[cond])}
        for src in ("keyphasor", "speed", "blocks"):
            active = ("sensor_fault", src) in self._open
            out[src] = {"sensor_fault": {"level": "WARN" if active else "OK", "values": {}}}
        return out

    # -- internals ----------------------------------------------------------------------------------------

    def _setup(self, block: ProbeBlock) -> None:
        self._names, self._angles, self._fs = block.names, tuple(block.angles_deg), float(block.fs_hz)
        self._t_first = block.first_sample_index / self._fs
        self._data = np.empty((len(block.names), max(4 * block.n_samples, int(2 * self._fs))))
        for i, n in enumerate(block.names):
            if n.endswith("_x") and n[:-2] + "_y" in block.names:
                plane = n[:-2]
                self._planes[plane] = _Plane(plane, i, block.names.index(plane + "_y"), self.config)

    def _append(self, data: np.ndarray) -> None:
        m = data.shape[1]
        if self._n + m > self._data.shape[1]:
            grown = np.empty((self._data.shape[0], max(2 * self._data.shape[1], self._n + m)))
            grown[:, :self._n] = self._data[:, :self._n]
            self._data = grown
        self._data[:, self._n:self._n + m] = data
        self._n += m

    def _trim(self, k_keep: int) -> None:
        drop = k_keep - self._k0
        if drop > self._data.shape[1] // 2 and drop <= self._n:
            self._data[:, :self._n - drop] = self._data[:, drop:self._n].copy()
            self._n -= drop
            self._k0 = k_keep

    def _record(self, ev: Event | None, cleared: Event | None, key: tuple[str, str]) -> None:
        if ev is not None:
            self._open[key] = len(self._events)
            self._events.append(ev)
        if cleared is not None:
            self._events[self._open.pop(key)] = cleared

    def _instant(self, where: str, t_s: float, detail: str) -> None:
        self._events.append(Event("sensor_fault", where, t_s, t_s, None, -1, None, detail))

    def _raise_fault(self, where: str, t_s: float, detail: str, revolution: int = -1) -> None:
        if ("sensor_fault", where) not in self._open:
            self._record(Event("sensor_fault", where, t_s, None, None, revolution, None, detail), None,
                         ("sensor_fault", where))

    def _clear_fault(self, where: str, t_s: float) -> None:
        key = ("sensor_fault", where)
        if key in self._open:
            event = self._events[self._open[key]]
            # A fault dated at a missing pulse's due time can be cleared by a revolution that opened earlier.
            self._record(None, replace(event, clear_s=max(t_s, event.onset_s)), key)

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
        fs, end_k = self._fs, self._k0 + self._n
        while True:
            i = self._rev - self._kp_base
            if i + 1 >= len(self._kp):
                self._keyphasor_timeout(i, end_k)
                break
            t_open, t_close = self._kp[i], self._kp[i + 1]
            kb = math.ceil(t_close * fs)
            if kb >= end_k:
                break  # samples not all in yet
            f = self._revolution(i, t_open, t_close)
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
            self._trim(max(self._k0, math.ceil(t_keep * fs) - 2))
        else:  # no pulse yet: keep what a late first pulse may still open
            t_keep = (end_k - 1) / fs - 2 * self.config.keyphasor_latency_s - 1.0
            self._trim(max(self._k0, math.floor(t_keep * fs)))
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

    def _revolution(self, i: int, t_open: float, t_close: float) -> Features | None:
        mc, fs, rev = self.config, self._fs, self._rev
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
            return None
        self._clear_fault("keyphasor", t_open)
        self._good_interval[rev] = period
        ka, kb = math.ceil(t_open * fs), math.ceil(t_close * fs)
        if ka - 1 < self._k0:
            if not self._started:
                return None  # before the analysis began (the first samples or pulses): nothing to report
            for p in self._planes.values():
                self._raise_fault(p.name, t_open, "no samples for the revolution", rev)
                p.reset()
            return None
        self._started = True
        x = self._data[:, ka - 1 - self._k0:kb + 1 - self._k0]
        t = (ka - 1 + np.arange(x.shape[1])) / fs
        t_prev = self._kp[i - 1] if i >= 1 and (rev - 1) in self._good_interval else None
        phase = revolution_phase(t, t_open, t_close, t_prev)
        bad = nonfinite_channels(x)
        inner = x[:, 1:-1]
        fit = fit_revolution(np.where(bad[:, None], 0.0, inner), phase[1:-1])
        grid_phase = 2 * np.pi * np.arange(mc.points_per_rev + 1) / mc.points_per_rev
        probes: dict[str, ProbeFeatures] = {}
        for c, name in enumerate(self._names):
            if not bad[c]:
                probes[name] = ProbeFeatures(float(fit.amp[c, 0]), float(fit.phase_deg[c, 0]),
                                             float(fit.amp[c, 1]), float(fit.phase_deg[c, 1]),
                                             float(fit.pp[c]), float(fit.dc[c]))
        planes: dict[str, PlaneFeatures] = {}
        lines: dict[str, tuple[Line, ...]] = {}
        rpm = 60.0 / period
        for p in self._planes.values():
            if bad[p.ix] or bad[p.iy]:
                self._raise_fault(p.name, t_open, "non-finite or missing samples", rev)
                p.reset()
                continue
            self._clear_fault(p.name, t_open)
            pf = self._plane(p, fit, x, inner, phase, grid_phase, rpm, t_open, rev)
            planes[p.name] = pf
            lines[p.name] = p.lines
        return Features(rev, t_open, t_close, rpm, MappingProxyType(probes), MappingProxyType(planes),
                        MappingProxyType(lines))

    def _plane(self, p: _Plane, fit: Any, x: np.ndarray, inner: np.ndarray, phase: np.ndarray,
               grid_phase: np.ndarray, rpm: float, t_open: float, rev: int) -> PlaneFeatures:
        mc = self.config
        ax, ay = self._angles[p.ix], self._angles[p.iy]
        ox, oy = orbit_xy(inner[p.ix], inner[p.iy], ax, ay)
        cx, cy = centerline(float(fit.dc[p.ix]), float(fit.dc[p.iy]), ax, ay)
        max_r = float(np.sqrt(np.max(ox * ox + oy * oy)))
        r_c = float(np.sqrt(np.max((ox - cx) ** 2 + (oy - cy) ** 2)))
        vx, vy = orbit_xy(fit.vector[p.ix, 0], fit.vector[p.iy, 0], ax, ay)
        semi = ellipse_semi_major(complex(vx), complex(vy))
        shape_ratio = r_c / semi if semi > 0 else 1.0
        amp1 = float(max(fit.amp[p.ix, 0], fit.amp[p.iy, 0]))
        # What the synchronous fit leaves, less what the latest window's low-order lines (whirl, subharmonics:
        # reported on their own) account for, plus the harmonics above 5X.
        nonsync = float(max(np.sqrt(max(fit.residual_rms[c] ** 2 - p.line_power, 0.0)
                                    + np.sum(fit.amp[c, _HF_FROM:] ** 2) / 2) for c in (p.ix, p.iy)))
        grid = np.vstack([np.interp(grid_phase, phase, x[p.ix]), np.interp(grid_phase, phase, x[p.iy])])
        p.grids.append(grid)
        p.count += 1
        gx, gy = orbit_xy(grid[0, 0], grid[1, 0], ax, ay)
        p.points.append(np.array([gx, gy]))
        p.speeds.append(rpm)
        p.extent.append(2 * r_c)
        if p.count >= mc.spectrum_revs and p.count % mc.spectrum_every == 0:
            self._spectrum(p, ax, ay, t_open, rev)
        v1 = complex(fit.vector[p.ix, 0])
        score, sig = rub_score(mc.rub, amp_1x=amp1, max_radius=max_r, gap=mc.rub_gaps.get(p.name),
                               nonsync=nonsync, fractional=p.frac_amp, reverse=p.reverse_amp,
                               shape_ratio=shape_ratio, baseline=p.baseline, v1=v1, speed_rpm=rpm)
        p.baseline.update(v1, shape_ratio, rpm)
        detail = "rub signatures: " + ", ".join(f"{k} {v:.2f}" for k, v in sig.items() if v >= 0.5)
        self._record(*p.latch["rub"].update(score >= 1.0, score < mc.rub.clear_score, t_open, rev,
                                            value=score, detail=detail), ("rub", p.name))
        p.values["rub"] = {"score": score, **sig}
        pp = float(max(fit.pp[p.ix], fit.pp[p.iy]))
        alert, danger = mc.levels.get(p.name, Levels()).at(rpm)
        hyst = 1 - mc.levels.get(p.name, Levels()).hysteresis
        for cond, lvl in (("alert", alert), ("danger", danger)):
            detail = f"peak-to-peak {pp * 1e6:.0f} um, level {lvl * 1e6:.0f} um"
            self._record(*p.latch[cond].update(pp > lvl, pp < hyst * lvl, t_open, rev, value=pp,
                                               detail=detail), (cond, p.name))
            p.values[cond] = {"pp_m": pp, "level_m": lvl}
        self._resonance(p, rpm, float(fit.amp[p.ix, 0]), float(fit.phase_deg[p.ix, 0]), t_open, rev)
        if p.count >= mc.chaos_revs and p.count % mc.chaos_every == 0:
            self._chaos(p, t_open, rev)
        return PlaneFeatures(cx, cy, max_r, score)

    def _spectrum(self, p: _Plane, ax: float, ay: float, t_open: float, rev: int) -> None:
        mc = self.config
        n = mc.points_per_rev
        g = np.concatenate([gr[:, :n] for gr in p.grids] + [p.grids[-1][:, n:]], axis=1)
        ox, oy = orbit_xy(g[0], g[1], ax, ay)
        phase = 2 * np.pi * np.arange(g.shape[1]) / n
        orders, amp = full_spectrum(ox, oy, phase, n)
        one_x = float(amp[np.argmin(np.abs(orders - 1.0))])
        floor = max(mc.line_min_amplitude, mc.line_min_rel_1x * one_x)
        p.lines = tuple(find_lines(orders, amp, min_amplitude=floor, min_rel=0.0))
        whirl = whirl_candidate(p.lines)
        whirl_order = p.whirl.update(whirl)
        # A forward line in the whirl band and not locked at ½X is a whirl candidate, not a subharmonic.
        fr = [f for f in fractional_lines(p.lines, tol=mc.fraction_tol)
              if whirl_candidate([f.line]) is None]
        p.frac_amp = max((f.line.amplitude for f in fr), default=0.0)
        # Reverse whirl counts where it exceeds the forward content at the same order: an elliptical
        # (anisotropic) forward whirl has a smaller reverse image, a friction-driven backward whirl does not.
        # A fractional line is the "fractional" signature already: not counted a second time as reverse.
        frac = [f.line for f in fractional_lines(p.lines, tol=mc.fraction_tol)]
        p.reverse_amp = sum(max(0.0, ln.amplitude - _amp_at(orders, amp, ln.order))
                            for ln in p.lines if ln.direction == "reverse" and not any(ln is f for f in frac))
        p.line_power = sum(ln.amplitude ** 2 for ln in p.lines if ln.order < 2.0)
        t0 = t_open  # a window reports at the start of its last revolution
        top = fr[0] if fr else None
        self._record(*p.latch["subharmonic"].update(
            top is not None, top is None, t0, rev, order=None if top is None else top.line.order,
            value=None if top is None else top.line.amplitude,
            detail="" if top is None else f"{top.fraction}X line, {top.line.direction}"),
            ("subharmonic", p.name))
        p.values["subharmonic"] = ({} if top is None else
                                   {"order": top.line.order, "amplitude_m": top.line.amplitude})
        self._record(*p.latch["oil_whirl"].update(
            whirl_order is not None, whirl_order is None, t0, rev, order=whirl_order,
            value=None if whirl is None else whirl.amplitude,
            detail="forward line at constant order"), ("oil_whirl", p.name))
        p.values["oil_whirl"] = {} if whirl_order is None else {"order": whirl_order}

    def _resonance(self, p: _Plane, rpm: float, amp: float, phase_deg: float, t_open: float,
                   rev: int) -> None:
        mc = self.config
        if p.sweep:
            d = rpm - p.sweep[-1][0]
            step = 1 if d > 1e-9 * rpm else -1 if d < -1e-9 * rpm else 0
            if step == 0 or (p.sweep_dir and step != p.sweep_dir):
                p.sweep, p.sweep_dir, p.reported = [], 0, []
            else:
                p.sweep_dir = step
        p.sweep.append((rpm, amp, phase_deg, t_open, rev))
        if len(p.sweep) > 20_000:
            del p.sweep[:len(p.sweep) - 20_000]
        if len(p.sweep) < 10 or rev % mc.resonance_every:
            return
        s, a, ph, ts, rv = (np.asarray(c) for c in zip(*p.sweep, strict=True))
        r = find_resonance(s, a, ph)
        if r is None or any(abs(r.critical_rpm / c - 1) < 0.02 for c in p.reported):
            return
        far = r.n2_rpm if p.sweep_dir > 0 else r.n1_rpm
        if (rpm - far) * p.sweep_dir <= 0:
            return  # still inside the half-power band
        order = np.argsort(s)
        near = r.n1_rpm if p.sweep_dir > 0 else r.n2_rpm
        t_in, t_out = float(np.interp(near, s[order], ts[order])), float(np.interp(far, s[order], ts[order]))
        p.reported.append(r.critical_rpm)
        k = int(np.argmin(np.abs(ts - t_in)))
        self._events.append(Event("resonance", p.name, t_in, t_out, 1.0, int(rv[k]), r.critical_rpm,
                                  f"critical {r.critical_rpm:.0f} rpm, Q {r.q:.1f}, phase change "
                                  f"{r.phase_change_deg:.0f} deg"))
        p.values["resonance"] = {"critical_rpm": r.critical_rpm, "q": r.q, "n1_rpm": r.n1_rpm,
                                 "n2_rpm": r.n2_rpm, "phase_change_deg": r.phase_change_deg}

    def _chaos(self, p: _Plane, t_open: float, rev: int) -> None:
        mc = self.config
        sp = np.asarray(p.speeds)
        if np.ptp(sp) > mc.chaos_speed_tol * sp.mean():
            return
        pts = np.asarray(p.points)
        step = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        half = len(step) // 2
        if np.mean(step[half:]) < mc.chaos_settling * np.mean(step[:half]):
            p.values["chaos"] = {"settling": 1.0}
            return  # a decaying transient (the section converging) is neither periodic yet nor chaotic
        extent = float(np.median(p.extent))
        try:
            res = classify(pts, tol_rel=mc.chaos_tol_rel, orbit_extent=extent)
        except ValueError:  # degenerate section (e.g. a shaft at rest): nothing to say
            return
        chaotic = res.motion == "chaotic"
        self._record(*p.latch["chaos"].update(chaotic, not chaotic, t_open, rev,
                                              value=res.K, detail=res.motion), ("chaos", p.name))
        p.values["chaos"] = {"K": float("nan") if res.K is None else res.K,
                             "period": float(res.period or 0)}
