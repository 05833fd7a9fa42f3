"""Streaming revolutions: cut the probe samples at the keyphasor instants and fit each revolution.

`RevolutionTracker` takes probe blocks and keyphasor instants in any interleaving (live, a pulse arrives at
the end of the chunk it falls in, before or after that chunk's block) and returns each revolution once its
closing pulse and all its samples are in. It cuts them with the monitor's slicer
(`rotor_rig.signal.revolutions`), so a revolution holds the same samples here as in the diagnosis. Per
revolution it gives the synchronous fit of `rotor_rig.diagnostics.order_tracking.fit_revolution` (1X vectors,
DC, peak-to-peak) over the samples inside it, with the shaft phase of `revolution_phase` (the quadratic
through three pulses), and the samples
resampled onto a grid uniform in phase (``points_per_rev`` per revolution, the first point at the keyphasor
instant): the orbit and the input of the cascade.

A gap in the blocks (``first_sample_index`` jumps) drops the revolutions it touches; a block at sample 0
again (a simulator reset) starts over, the revolution count going on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rotor_rig.diagnostics.order_tracking import RevolutionFit, fit_revolution
from rotor_rig.probes import ProbeBlock
from rotor_rig.signal.revolutions import (
    RevolutionSpan,
    SampleBuffer,
    cut_revolution,
    first_sample_at_or_after,
)

__all__ = ["Revolution", "RevolutionTracker"]


@dataclass(frozen=True)
class Revolution:
    """One revolution of every channel.

    Attributes
    ----------
    index : int
        Revolution count (0 opens at the first keyphasor pulse seen).
    t_open_s, t_close_s : float
        The keyphasor instants that open and close it (s).
    speed_rpm : float
        60 / (t_close − t_open).
    fit : RevolutionFit
        The synchronous fit, per channel, in the unit of ``resampled`` (m).
    resampled : numpy.ndarray
        Shape (n_channels, points_per_rev): the samples at phase 2π j / points_per_rev (m), linear
        interpolation; column 0 is the reading at the keyphasor instant.
    """

    index: int
    t_open_s: float
    t_close_s: float
    speed_rpm: float
    fit: RevolutionFit
    resampled: np.ndarray


class RevolutionTracker:
    """See the module docstring.

    Parameters
    ----------
    points_per_rev : int
        Phase-grid points per revolution of `Revolution.resampled`.
    n_harmonics : int
        Harmonics of the synchronous fit.
    convert : callable, optional
        Applied to each block's data on arrival (e.g. gap volts to metres).
    """

    def __init__(self, points_per_rev: int = 64, n_harmonics: int = 4, convert=None) -> None:
        self.ppr = int(points_per_rev)
        self.n_harmonics = int(n_harmonics)
        self.convert = convert
        self._grid = 2 * np.pi * np.arange(self.ppr) / self.ppr
        self._count = 0  # revolutions returned or dropped, over resets
        self._start_over()

    def _start_over(self) -> None:
        self.fs_hz = 0.0
        self._buf: SampleBuffer | None = None
        self._kp: list[float] = []  # pulses from the one before the next revolution's opening on
        self._next = 0  # index in _kp of the next revolution's opening pulse
        self._prev_ok = False  # _kp[_next - 1] is a usable previous pulse

    @property
    def count(self) -> int:
        """Revolutions opened so far (returned or dropped)."""
        return self._count

    def feed_block(self, block: ProbeBlock) -> list[Revolution]:
        data = block.data if self.convert is None else self.convert(block.data)
        k = block.first_sample_index
        if self._buf is not None and k == 0 and self._buf.end > 0:
            self._start_over()
        if self._buf is None or self._buf.n_channels != data.shape[0]:
            self.fs_hz = float(block.fs_hz)
            self._buf = SampleBuffer(data.shape[0], self.fs_hz, 2 * data.shape[1])
            self._buf.restart(k)
        elif k != self._buf.end:  # a gap (or an overlap): the revolutions across it are lost
            self._buf.restart(k)
            self._drop_before(k / self.fs_hz)
        self._buf.append(data)
        return self._ready()

    def feed_keyphasor(self, t_s: float) -> list[Revolution]:
        if self._kp and t_s <= self._kp[-1]:
            if t_s < self._kp[-1] - 1.0:  # time went back: a reset
                self._kp, self._next, self._prev_ok = [], 0, False
            else:
                return []
        self._kp.append(float(t_s))
        return self._ready()

    def _drop_before(self, t_s: float) -> None:
        """Skip revolutions that open before ``t_s`` (their samples are gone)."""
        while self._next + 1 < len(self._kp) and self._kp[self._next] < t_s:
            self._next += 1
            self._count += 1
            self._prev_ok = False

    def _ready(self) -> list[Revolution]:
        out: list[Revolution] = []
        if self._buf is None:
            return out
        while self._next + 1 < len(self._kp):
            span = RevolutionSpan.between(self._kp[self._next], self._kp[self._next + 1], self.fs_hz)
            if span.cut_stop > self._buf.end:
                break
            if span.cut_start < self._buf.start:  # its first samples are not in the buffer
                self._next += 1
                self._count += 1
                self._prev_ok = False
                continue
            t_prev = self._kp[self._next - 1] if self._prev_ok and self._next > 0 else None
            out.append(self._fit(span, t_prev))
            self._next += 1
            self._count += 1
            self._prev_ok = True
        self._trim()
        return out

    def _fit(self, span: RevolutionSpan, t_prev: float | None) -> Revolution:
        # Samples inside [t_open, t_close) are fitted; the one before t_open and the one at or after t_close
        # bound the phase interpolation.
        cut = cut_revolution(self._buf, span, t_prev)
        fit = fit_revolution(cut.inner, cut.inner_phase_rad, self.n_harmonics)
        res = np.empty((cut.data.shape[0], self.ppr))
        for c in range(cut.data.shape[0]):
            res[c] = np.interp(self._grid, cut.phase_rad, cut.data[c])
        return Revolution(self._count, span.t_open_s, span.t_close_s, 60.0 / (span.t_close_s - span.t_open_s),
                          fit, res)

    def _trim(self) -> None:
        """Forget samples before the next revolution's opening and pulses before the one preceding it."""
        if self._next >= 2:
            drop = self._next - 1
            del self._kp[:drop]
            self._next -= drop
        if self._next < len(self._kp):  # from the sample before the one before the next opening pulse
            keep_from = first_sample_at_or_after(self._kp[self._next], self.fs_hz) - 2
        else:  # no pulse to wait for: keep the last 2 s (a revolution at 60 rpm, half the rig's lowest)
            keep_from = self._buf.end - int(2 * self.fs_hz)
        self._buf.forget_before(max(keep_from, self._buf.start))
