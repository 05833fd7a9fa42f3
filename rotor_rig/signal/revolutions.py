"""The one revolution slicer: which samples of a stream belong to the revolution between two keyphasor
instants, and those samples with the shaft phase at each.

Samples lie on the absolute grid ``k / fs_hz`` (`rotor_rig.probes.ProbeBlock`). A revolution opened at
``t_open`` and closed at ``t_close`` holds the samples ``first <= k < stop``, where ``first`` and ``stop`` are
the first samples at or after each instant (`first_sample_at_or_after`). The cut also keeps one sample on
each side, ``first - 1`` and ``stop``, which bound the phase interpolation onto a uniform phase grid.

`SampleBuffer` holds a stream's recent samples by absolute index; `cut_revolution` cuts one revolution out of
it. The monitor (`rotor_rig.diagnostics.Monitor`) and the viewer (`rotor_rig.view.RevolutionTracker`) both
slice through here, so a revolution holds the same samples in both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["RevolutionSamples", "RevolutionSpan", "SampleBuffer", "cut_revolution",
           "first_sample_at_or_after", "revolution_phase"]

_ULPS = 4
"""Rounding allowance of ``t * fs`` (units in the last place): an instant computed as ``k / fs`` (on the grid)
comes back within about two ulps of k, and must select sample k, not k + 1."""


def first_sample_at_or_after(t_s: float, fs_hz: float) -> int:
    """Index k of the first sample at or after ``t_s`` on the grid ``k / fs_hz``.

    An instant on the grid (``t_s = k / fs_hz`` up to rounding) selects sample k itself, whatever its
    magnitude: ``t_s * fs_hz`` is allowed a few units in the last place of error.

    >>> first_sample_at_or_after(0.1, 25_600.0), first_sample_at_or_after(0.1 + 1e-9, 25_600.0)
    (2560, 2561)
    >>> first_sample_at_or_after(3 / 25_600.0, 25_600.0), first_sample_at_or_after(-0.5 / 25_600.0, 25_600.0)
    (3, 0)
    """
    x = float(t_s) * float(fs_hz)
    return math.ceil(x - _ULPS * math.ulp(x))


def revolution_phase(t_s: np.ndarray, t_open: float, t_close: float, t_prev: float | None = None
                     ) -> np.ndarray:
    """Shaft phase (rad, 0 at ``t_open``) at ``t_s`` inside the revolution [t_open, t_close].

    Parameters
    ----------
    t_s : numpy.ndarray
        Sample times (s).
    t_open, t_close : float
        Keyphasor instants opening and closing the revolution (s).
    t_prev : float, optional
        The keyphasor before ``t_open`` (s); with it the phase is the exact quadratic of a constant
        acceleration, without it linear in time.
    """
    t = np.asarray(t_s, dtype=float) - t_open
    T = t_close - t_open
    if t_prev is None:
        return 2 * np.pi * t / T
    P = t_open - t_prev
    # φ(t) = α t + β t², with φ(−P) = −2π and φ(T) = 2π.
    beta = 2 * np.pi * (P - T) / (P * T * (P + T))
    alpha = 2 * np.pi / T - beta * T
    return t * (alpha + beta * t)


@dataclass(frozen=True)
class RevolutionSpan:
    """The samples of one revolution.

    Attributes
    ----------
    t_open_s, t_close_s : float
        The keyphasor instants that open and close it (s).
    first, stop : int
        Absolute indices: the samples ``first <= k < stop`` lie in [t_open_s, t_close_s).
    """

    t_open_s: float
    t_close_s: float
    first: int
    stop: int

    @staticmethod
    def between(t_open_s: float, t_close_s: float, fs_hz: float) -> RevolutionSpan:
        """The span between two keyphasor instants on the grid ``k / fs_hz``."""
        return RevolutionSpan(t_open_s, t_close_s, first_sample_at_or_after(t_open_s, fs_hz),
                              first_sample_at_or_after(t_close_s, fs_hz))

    @property
    def cut_start(self) -> int:
        """First sample of the cut: the one before the opening instant."""
        return self.first - 1

    @property
    def cut_stop(self) -> int:
        """End (exclusive) of the cut: one past the first sample at or after the closing instant."""
        return self.stop + 1


@dataclass(frozen=True)
class RevolutionSamples:
    """One revolution cut out of a stream, with one bounding sample on each side.

    Attributes
    ----------
    span : RevolutionSpan
    data : numpy.ndarray
        Shape (n_channels, stop - first + 2): samples ``first - 1 .. stop`` (a view of the buffer: copy it
        to keep it).
    t_s : numpy.ndarray
        Their times (s), ``k / fs_hz``.
    phase_rad : numpy.ndarray
        Shaft phase at them (rad, 0 at the opening instant), `revolution_phase`.
    """

    span: RevolutionSpan
    data: np.ndarray
    t_s: np.ndarray
    phase_rad: np.ndarray

    @property
    def inner(self) -> np.ndarray:
        """The samples inside the revolution, ``first .. stop - 1``."""
        return self.data[:, 1:-1]

    @property
    def inner_phase_rad(self) -> np.ndarray:
        """The shaft phase at `inner`."""
        return self.phase_rad[1:-1]


class SampleBuffer:
    """Recent samples of a stream by absolute index: append at the end, forget from the start.

    Parameters
    ----------
    n_channels : int
    fs_hz : float
        Sample rate (Hz) of the grid ``k / fs_hz``.
    capacity : int
        Initial columns; the buffer grows as needed.
    """

    def __init__(self, n_channels: int, fs_hz: float, capacity: int = 0) -> None:
        self.fs_hz = float(fs_hz)
        self._data = np.empty((int(n_channels), int(capacity)))
        self.start = 0  # absolute index of the first held sample
        self._n = 0  # held samples

    @property
    def n_channels(self) -> int:
        return int(self._data.shape[0])

    @property
    def end(self) -> int:
        """Absolute index one past the last held sample."""
        return self.start + self._n

    def restart(self, start: int) -> None:
        """Forget every sample; the next appended sample has index ``start``."""
        self.start, self._n = int(start), 0

    def append(self, data: np.ndarray) -> None:
        """Add samples, shape (n_channels, m), at indices ``end .. end + m - 1``."""
        m = data.shape[1]
        if self._n + m > self._data.shape[1]:
            grown = np.empty((self._data.shape[0], max(2 * self._data.shape[1], self._n + m)))
            grown[:, :self._n] = self._data[:, :self._n]
            self._data = grown
        self._data[:, self._n:self._n + m] = data
        self._n += m

    def forget_before(self, k: int) -> None:
        """Let go of samples before index ``k`` (done once they fill half the buffer, to move data rarely)."""
        drop = k - self.start
        if drop > self._data.shape[1] // 2 and drop <= self._n:
            self._data[:, :self._n - drop] = self._data[:, drop:self._n].copy()
            self._n -= drop
            self.start = k

    def holds(self, span: RevolutionSpan) -> bool:
        """Whether every sample of the cut of ``span`` is held."""
        return span.cut_start >= self.start and span.cut_stop <= self.end

    def window(self, k_a: int, k_b: int) -> np.ndarray:
        """Samples ``k_a <= k < k_b`` (a view), which must be held."""
        return self._data[:, k_a - self.start:k_b - self.start]


def cut_revolution(buffer: SampleBuffer, span: RevolutionSpan, t_prev_s: float | None = None
                   ) -> RevolutionSamples:
    """The samples of ``span`` (`SampleBuffer.holds` it) with the shaft phase at each.

    Parameters
    ----------
    buffer : SampleBuffer
    span : RevolutionSpan
    t_prev_s : float, optional
        The keyphasor instant before ``span.t_open_s`` (s): the phase is then the quadratic through the three
        instants (constant acceleration), else linear in time (`revolution_phase`).
    """
    data = buffer.window(span.cut_start, span.cut_stop)
    t = (span.cut_start + np.arange(data.shape[1])) / buffer.fs_hz
    return RevolutionSamples(span, data, t, revolution_phase(t, span.t_open_s, span.t_close_s, t_prev_s))
