"""`RigViewLogger`: the rig's data as Rerun columns, from library objects.

Feed it what the rig publishes, in any interleaving (live) or in time order (offline): probe blocks
(`rotor_rig.probes.ProbeBlock`), keyphasor instants (s), speed readings, simulator statistics and condition
events (`rotor_rig.diagnostics.Event`). It buffers and sends column chunks with ``rr.send_columns`` every
``flush_period_s`` of data time (and on `flush`), so logging costs a few calls per second of data however
many samples:

* ``timebase/<plane>/<probe>``: the waveform (µm), decimated to ``waveform_points_per_s`` display points per
  second by `minmax_envelope`;
* per revolution (timelines ``sim_time`` at the closing pulse and ``revolution``; the Bode rows also
  ``speed_rpm``):
  ``orbit/<plane>/direct`` and ``orbit/<plane>/filtered_1x`` (line strips, µm, rig frame drawn y up) with
  their keyphasor dots ``orbit/<plane>/keyphasor`` (two points, on the direct and the 1X orbit: the orbit at
  the keyphasor instant, the bright spot of an oscilloscope's Z-axis blanking), drawn every
  ``orbit_period_s``; and exactly one row per revolution of ``bode/<plane>/amplitude`` (1X, µm
  peak-to-peak) and ``bode/<plane>/phase`` (1X phase lag, deg), each with the X and the Y probe as two series,
  ``centerline/<plane>/position`` (the mean shaft position over the revolution, µm) and
  ``centerline/<plane>/xy`` (its x and y);
* ``spectrum/<plane>``: the full order spectrum of each window of revolutions (bar chart, µm), and
  ``cascade/<plane>``: the cascade image (speed bins × orders, µm; the rows from the lowest to the highest
  speed reached), every ``cascade_period_s`` of data time;
* ``orbit/<plane>/clearance`` and ``centerline/<plane>/clearance``: the clearance circle (static);
* ``speed/rpm``, ``stats/rtf``, ``stats/target_rtf``; ``events``: a text log line per event onset and clear.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import rerun as rr

from rotor_rig.diagnostics.events import Event
from rotor_rig.diagnostics.monitor import SEVERITY
from rotor_rig.probes import ProbeBlock

from .cascade import Cascade
from .decimate import minmax_envelope
from .layout import UM, ViewLayout
from .revolutions import Revolution, RevolutionTracker

__all__ = ["RigViewLogger", "ViewSettings", "event_text"]

ERROR_CONDITIONS = tuple(c for c, level in SEVERITY.items() if level == "ERROR")  # rub, danger, crack
DIRECT, FILTERED = [80, 160, 255], [255, 170, 40]  # orbit colours: unfiltered blue, 1X orange


@dataclass(frozen=True)
class ViewSettings:
    """What is sent, and how often.

    Attributes
    ----------
    waveform_points_per_s : float
        Display points per second per channel of the timebase (a min and a max per bin).
    orbit_points : int
        Points of each revolution's orbit strips (a divisor of ``points_per_rev``).
    orbit_period_s : float
        Shortest data time between two orbits drawn (s): 0 draws every revolution; on long recordings a
        few tens of orbits per second of data keep the file small (the Bode, centerline and keyphasor rows
        stay one per revolution).
    points_per_rev : int
        Phase-grid points per revolution (the cascade reaches order points_per_rev / 2).
    n_harmonics : int
        Harmonics of the per-revolution synchronous fit.
    cascade_window_revs, cascade_bin_rpm, cascade_max_order : int, float, float
        Revolutions per spectrum, the speed bin of a cascade row (rpm), the largest |order| shown.
    speed_range_rpm : tuple of float
        Speed axis of the cascade (rpm).
    cascade_period_s : float
        Data time between two logs of the cascade image (s).
    spectrum_period_s : float
        Data time between two logs of the latest full spectrum per plane (s).
    flush_period_s : float
        Data time buffered before the columns are sent (s).
    """

    waveform_points_per_s: float = 1000.0
    orbit_points: int = 32
    orbit_period_s: float = 0.0
    points_per_rev: int = 64
    n_harmonics: int = 2
    cascade_window_revs: int = 8
    cascade_bin_rpm: float = 100.0
    cascade_max_order: float = 4.0
    speed_range_rpm: tuple[float, float] = (0.0, 10_000.0)
    cascade_period_s: float = 5.0
    spectrum_period_s: float = 1.0
    flush_period_s: float = 1.0

    @staticmethod
    def from_config(cfg, **kw) -> ViewSettings:
        """Settings with the cascade's speed axis from a `RigConfig`'s speed limits (None: defaults)."""
        if cfg is not None and "speed_range_rpm" not in kw:
            kw["speed_range_rpm"] = (0.0, float(cfg.solver.max_speed_rpm))
        return ViewSettings(**kw)


def event_text(e: Event, active: bool) -> tuple[float, str, str]:
    """(time (s), text, level) of the text-log line for an event's onset (``active``) or clear."""
    if active:
        extra = "".join([f" order {e.order:.3g}X" if e.order is not None else "",
                         f" value {e.value:.4g}" if e.value is not None else ""])
        level = "ERROR" if e.condition in ERROR_CONDITIONS else "WARN"
        return (e.onset_s, f"{e.condition} at {e.probe}: onset {e.onset_s:.3f} s (revolution "
                f"{e.revolution}){extra}; {e.detail}", level)
    t = e.clear_s if e.clear_s is not None else e.onset_s
    return t, f"{e.condition} at {e.probe}: cleared {t:.3f} s (onset {e.onset_s:.3f} s)", "INFO"


def circle(radius: float, n: int = 129) -> np.ndarray:
    a = np.linspace(0.0, 2 * np.pi, n)
    return np.stack([radius * np.cos(a), radius * np.sin(a)], axis=1).astype(np.float32)


class _Columns:
    """Rows of one entity buffered until sent: time indexes plus one value array per row."""

    def __init__(self) -> None:
        self.t: list[float] = []
        self.rev: list[int] = []
        self.rpm: list[int] = []
        self.v: list = []

    def add(self, t: float, value, rev: int | None = None, rpm: int | None = None) -> None:
        self.t.append(t)
        self.v.append(value)
        if rev is not None:
            self.rev.append(rev)
        if rpm is not None:
            self.rpm.append(rpm)

    def indexes(self) -> list:
        idx = [rr.TimeColumn("sim_time", duration=np.asarray(self.t))]
        if self.rev:
            idx.append(rr.TimeColumn("revolution", sequence=np.asarray(self.rev, dtype=np.int64)))
        if self.rpm:
            idx.append(rr.TimeColumn("speed_rpm", sequence=np.asarray(self.rpm, dtype=np.int64)))
        return idx


class RigViewLogger:
    """See the module docstring.

    Parameters
    ----------
    recording : rerun.RecordingStream
        Where to send (``rr.save``, ``rr.connect_grpc`` or ``rr.serve_grpc`` already set on it).
    cfg : rotor_rig.config.RigConfig, optional
        For the clearance circles (bearing clearance, rub gap); None draws none.
    settings : ViewSettings, optional
    """

    def __init__(self, recording: rr.RecordingStream, cfg=None, settings: ViewSettings | None = None) -> None:
        self.rec = recording
        self.cfg = cfg
        self.s = settings or ViewSettings.from_config(cfg)
        if self.s.points_per_rev % self.s.orbit_points:
            raise ValueError(f"orbit_points {self.s.orbit_points} must divide points_per_rev "
                             f"{self.s.points_per_rev}")
        self.layout: ViewLayout | None = None
        self.tracker: RevolutionTracker | None = None
        self.cascades: dict[str, Cascade] = {}
        self._wave_t: list[np.ndarray] = []
        self._wave_x: list[np.ndarray] = []
        self._bin = 1
        self._cols: dict[str, _Columns] = {}
        self._kind: dict[str, str] = {}
        self._t_data = -math.inf
        self._t_flushed = -math.inf
        self._t_cascade = -math.inf
        self._cascade_dirty = False
        self.n_revolutions = 0
        self.n_orbits = 0
        self._revs: list[tuple[Revolution, bool]] = []
        self._spectrum: dict[str, tuple[float, np.ndarray]] = {}
        self._t_spectrum = -math.inf
        self._t_orbit = -math.inf
        self.n_samples = 0
        self.n_waveform_points = 0
        phase = 2 * np.pi * np.arange(self.s.points_per_rev + 1) / self.s.points_per_rev
        self._orbit_phase = phase[:: self.s.points_per_rev // self.s.orbit_points]  # closed strip

    # -- input -------------------------------------------------------------------------------------------

    def feed_block(self, block: ProbeBlock) -> None:
        """One probe block (any unit the block names)."""
        if self.layout is None or self.layout.names != block.names:
            self._start(block)
        self.n_samples += block.n_samples
        self._wave_t.append(block.t_s)
        self._wave_x.append(self.layout.metres(block.data) * UM)
        self._revolutions(self.tracker.feed_block(block))
        self._advance((block.first_sample_index + block.n_samples) / block.fs_hz)

    def feed_keyphasor(self, t_s: float) -> None:
        """One keyphasor instant (s)."""
        if self.tracker is not None:
            self._revolutions(self.tracker.feed_keyphasor(float(t_s)))

    def feed_speed(self, t_s: float, speed_rpm: float) -> None:
        self._col("speed/rpm", "scalar").add(float(t_s), float(speed_rpm))
        self._advance(float(t_s))

    def feed_stats(self, sim_time_s: float, rtf: float, target_rtf: float | None = None) -> None:
        """One /rig/stats report: the achieved real-time factor (and its target) at ``sim_time_s``."""
        self._col("stats/rtf", "scalar").add(float(sim_time_s), float(rtf))
        if target_rtf is not None:
            self._col("stats/target_rtf", "scalar").add(float(sim_time_s), float(target_rtf))

    def feed_event(self, event: Event, active: bool) -> None:
        """A condition event's onset (``active``) or clear."""
        t, text, level = event_text(event, active)
        self._col("events", "text").add(float(t), (text, level))

    # -- output ------------------------------------------------------------------------------------------

    def flush(self, cascades: bool = True) -> None:
        """Send everything buffered, and the cascade images if they changed (unless ``cascades`` is false:
        they then go out every ``cascade_period_s`` of data time as usual)."""
        self._send_waveforms(final=True)
        self._send_columns()
        if self._spectrum:
            self._send_spectra()
        if cascades and self._cascade_dirty:
            self._send_cascades(self._t_data)
        self._t_flushed = self._t_data

    def _advance(self, t_s: float) -> None:
        self._t_data = max(self._t_data, t_s)
        if self._t_data - self._t_flushed >= self.s.flush_period_s:
            self._send_waveforms(final=False)
            self._send_columns()
            self._t_flushed = self._t_data
        if self._cascade_dirty and self._t_data - self._t_cascade >= self.s.cascade_period_s:
            self._send_cascades(self._t_data)

    def _start(self, block: ProbeBlock) -> None:
        if self.layout is not None:
            self.flush()
        self.layout = ViewLayout.from_config(block, self.cfg)
        layout = self.layout
        self.tracker = RevolutionTracker(self.s.points_per_rev, self.s.n_harmonics, convert=layout.metres)
        self._bin = max(1, round(2 * block.fs_hz / self.s.waveform_points_per_s))
        lo, hi = self.s.speed_range_rpm
        self.cascades = {p.name: Cascade(lo, hi, self.s.cascade_bin_rpm, self.s.points_per_rev,
                                         self.s.cascade_window_revs, self.s.cascade_max_order)
                         for p in layout.planes}
        rec = self.rec
        for p in layout.planes:
            names = [layout.names[p.ix], layout.names[p.iy]]
            for n in names:
                rr.log(f"timebase/{p.name}/{n}", rr.SeriesLines(names=n, widths=1.0), static=True,
                       recording=rec)
            # One entity per plane with the X and the Y probe as two series (one row per revolution).
            rr.log(f"bode/{p.name}/amplitude", rr.SeriesLines(names=[f"{n} 1X µm pp" for n in names]),
                   static=True, recording=rec)
            rr.log(f"bode/{p.name}/phase",
                   rr.SeriesPoints(names=[f"{n} 1X lag deg" for n in names], marker_sizes=[1.5, 1.5]),
                   static=True, recording=rec)
            rr.log(f"centerline/{p.name}/xy", rr.SeriesLines(names=[f"{p.name} x µm", f"{p.name} y µm"]),
                   static=True, recording=rec)
            # Style only (from_fields): a static strips or positions component would shadow the rows.
            for k, color in (("direct", DIRECT), ("filtered_1x", FILTERED)):
                rr.log(f"orbit/{p.name}/{k}", rr.LineStrips2D.from_fields(colors=[color], radii=-1.2),
                       static=True, recording=rec)
            rr.log(f"orbit/{p.name}/keyphasor",
                   rr.Points2D.from_fields(colors=[DIRECT, FILTERED], radii=-4.0), static=True, recording=rec)
            rr.log(f"centerline/{p.name}/position",
                   rr.Points2D.from_fields(colors=[[120, 220, 120]], radii=-2.0), static=True, recording=rec)
            if p.clearance_m is not None:
                ring = circle(p.clearance_m * UM)
                label = f"clearance {p.clearance_m * UM:.0f} µm"
                for view in ("orbit", "centerline"):
                    rr.log(f"{view}/{p.name}/clearance", rr.LineStrips2D([ring], colors=[[200, 60, 60]],
                                                                          radii=-1.0, labels=[label]),
                           static=True, recording=rec)
        rr.log("speed/rpm", rr.SeriesLines(names="speed rpm"), static=True, recording=rec)
        rr.log("stats/rtf", rr.SeriesLines(names="real-time factor"), static=True, recording=rec)
        rr.log("stats/target_rtf", rr.SeriesLines(names="target", colors=[[150, 150, 150]]), static=True,
               recording=rec)

    def _col(self, path: str, kind: str) -> _Columns:
        c = self._cols.get(path)
        if c is None:
            c = self._cols[path] = _Columns()
            self._kind[path] = kind
        return c

    def _revolutions(self, revs: list[Revolution]) -> None:
        """Buffer revolutions (sent, vectorised over them, with the other columns)."""
        for r in revs:
            self.n_revolutions += 1
            draw = r.t_close_s - self._t_orbit >= self.s.orbit_period_s - 1e-12
            if draw:
                self._t_orbit = r.t_close_s
                self.n_orbits += 1
            self._revs.append((r, draw))

    def _send_revolutions(self) -> None:
        if not self._revs or self.layout is None:
            return
        revs, draw = [r for r, _ in self._revs], np.array([d for _, d in self._revs])
        self._revs = []
        t = np.array([r.t_close_s for r in revs])
        index = np.array([r.index for r in revs], dtype=np.int64)
        rpm = np.array([r.speed_rpm for r in revs])
        res = np.stack([r.resampled for r in revs])  # (R, C, ppr), m
        vec = np.stack([r.fit.vector[:, 0] for r in revs])  # (R, C) 1X vectors
        amp = np.stack([r.fit.amp[:, 0] for r in revs])
        lag = np.stack([r.fit.phase_deg[:, 0] for r in revs])
        dc = np.stack([r.fit.dc for r in revs])
        by_rev = [rr.TimeColumn("sim_time", duration=t), rr.TimeColumn("revolution", sequence=index)]
        bode_idx = [*by_rev, rr.TimeColumn("speed_rpm", sequence=np.round(rpm).astype(np.int64))]
        drawn = [rr.TimeColumn("sim_time", duration=t[draw]),
                 rr.TimeColumn("revolution", sequence=index[draw])]
        step = self.s.points_per_rev // self.s.orbit_points
        cos1, sin1 = np.cos(self._orbit_phase), np.sin(self._orbit_phase)
        rec = self.rec
        for p in self.layout.planes:
            xy = np.einsum("ij,rjk->rik", p.to_xy, res[:, [p.ix, p.iy], :]) * UM  # (R, 2, ppr), µm
            v = vec[:, [p.ix, p.iy]]
            d1 = v.real[:, :, None] * cos1 - v.imag[:, :, None] * sin1  # Re(V e^{iφ}), (R, 2, n + 1)
            xy1 = np.einsum("ij,rjk->rik", p.to_xy, d1) * UM
            pos = np.einsum("ij,rj->ri", p.to_xy, dc[:, [p.ix, p.iy]]) * UM  # (R, 2)
            if draw.any():
                strip = np.concatenate([xy[draw][:, :, ::step], xy[draw][:, :, :1]], axis=2)
                for name, s_ in (("direct", strip), ("filtered_1x", xy1[draw])):
                    rr.send_columns(f"orbit/{p.name}/{name}", indexes=drawn,
                                    columns=rr.LineStrips2D.columns(strips=_flip_rows(s_)), recording=rec)
            if draw.any():  # the keyphasor dots: the orbits' points at the keyphasor instant, [direct, 1X]
                kp = np.stack([xy[draw][:, :, 0], xy1[draw][:, :, 0]], axis=1)  # (R', 2 dots, 2)
                kp[:, :, 1] *= -1
                rr.send_columns(f"orbit/{p.name}/keyphasor", indexes=drawn,
                                columns=rr.Points2D.columns(positions=kp.reshape(-1, 2).astype(np.float32)
                                                            ).partition([2] * len(kp)), recording=rec)
            rr.send_columns(f"centerline/{p.name}/position", indexes=by_rev,
                            columns=rr.Points2D.columns(positions=_flip_points(pos)), recording=rec)
            rr.send_columns(f"centerline/{p.name}/xy", indexes=by_rev,
                            columns=rr.Scalars.columns(scalars=pos), recording=rec)
            pair = [p.ix, p.iy]
            rr.send_columns(f"bode/{p.name}/amplitude", indexes=bode_idx,
                            columns=rr.Scalars.columns(scalars=2 * amp[:, pair] * UM), recording=rec)
            rr.send_columns(f"bode/{p.name}/phase", indexes=bode_idx,
                            columns=rr.Scalars.columns(scalars=lag[:, pair]), recording=rec)
            cascade = self.cascades[p.name]
            for r in range(len(revs)):
                row = cascade.feed(xy[r, 0], xy[r, 1], rpm[r])
                if row is not None:
                    self._spectrum[p.name] = (float(t[r]), row[1])
                    self._cascade_dirty = True
        t_last = float(t[-1])
        if t_last - self._t_spectrum >= self.s.spectrum_period_s:
            self._send_spectra()

    def _send_spectra(self) -> None:
        """The latest full spectrum of each plane, as a bar chart against order."""
        for name, (t_s, row) in self._spectrum.items():
            rr.set_time("sim_time", duration=t_s, recording=self.rec)
            orders = self.cascades[name].orders.astype(np.float32)
            widths = np.full(len(orders), 0.8 * (orders[1] - orders[0]), dtype=np.float32)
            rr.log(f"spectrum/{name}", rr.BarChart(row, abscissa=orders, widths=widths), recording=self.rec)
            self._t_spectrum = max(self._t_spectrum, t_s)
        self._spectrum = {}

    def _send_waveforms(self, final: bool) -> None:
        """Send the whole display bins buffered (and on ``final`` the rest as raw samples)."""
        if not self._wave_t or self.layout is None:
            return
        t = np.concatenate(self._wave_t)
        x = np.concatenate(self._wave_x, axis=1)
        n = (len(t) // self._bin) * self._bin
        rest = slice(len(t), len(t)) if final else slice(n, len(t))
        self._wave_t, self._wave_x = [t[rest]], [x[:, rest]]
        for p in self.layout.planes:
            for c in (p.ix, p.iy):
                tt, xx = minmax_envelope(t[:n], x[c, :n], self._bin)
                if final and n < len(t):
                    tt, xx = np.concatenate([tt, t[n:]]), np.concatenate([xx, x[c, n:]])
                if len(tt) == 0:
                    continue
                self.n_waveform_points += len(tt)
                rr.send_columns(f"timebase/{p.name}/{self.layout.names[c]}",
                                indexes=[rr.TimeColumn("sim_time", duration=tt)],
                                columns=rr.Scalars.columns(scalars=xx), recording=self.rec)

    def _send_columns(self) -> None:
        self._send_revolutions()
        for path, c in self._cols.items():
            if not c.t:
                continue
            kind = self._kind[path]
            if kind == "scalar":
                cols = rr.Scalars.columns(scalars=np.asarray(c.v, dtype=float))
            elif kind == "strip":
                cols = rr.LineStrips2D.columns(strips=np.asarray(c.v, dtype=np.float32))
            elif kind == "point":
                cols = rr.Points2D.columns(positions=np.asarray(c.v, dtype=np.float32))
            else:  # text
                cols = rr.TextLog.columns(text=[v[0] for v in c.v], level=[v[1] for v in c.v])
            rr.send_columns(path, indexes=c.indexes(), columns=cols, recording=self.rec)
            self._cols[path] = _Columns()

    def _send_cascades(self, t_s: float) -> None:
        rr.set_time("sim_time", duration=t_s, recording=self.rec)
        for name, c in self.cascades.items():
            image, lo, hi = c.seen()
            if not len(image):
                continue
            # The highest speed on top, as a cascade plot reads.
            dims = [f"speed {hi:.0f} (top) to {lo:.0f} rpm, {c.bin_rpm:g} per row",
                    f"order {c.orders[0]:g}..{c.orders[-1]:g}"]
            rr.log(f"cascade/{name}", rr.Tensor(image[::-1], dim_names=dims), recording=self.rec)
        self._t_cascade = t_s
        self._cascade_dirty = False


def _flip_rows(xy: np.ndarray) -> np.ndarray:
    """Rig (x, y) strips of shape (R, 2, n) to Rerun 2-D view points (y down) of shape (R, n, 2), float32."""
    out = np.empty((xy.shape[0], xy.shape[2], 2), dtype=np.float32)
    out[:, :, 0] = xy[:, 0, :]
    out[:, :, 1] = -xy[:, 1, :]
    return out


def _flip_points(xy: np.ndarray) -> np.ndarray:
    """Rig (x, y) points of shape (R, 2) to Rerun 2-D view points (y down), float32."""
    return np.stack([xy[:, 0], -xy[:, 1]], axis=1).astype(np.float32)
