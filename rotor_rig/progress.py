"""A progress bar with an ETA on stderr: redrawn in place on a terminal, else a line per 10 %."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressBar:
    """Call with (done, total) as work completes; `close` ends the line.

    Parameters
    ----------
    label : str
        Text before the bar.
    stream : file, optional
        Where to draw (default ``sys.stderr``).
    """

    def __init__(self, label: str, stream: TextIO | None = None, width: int = 30) -> None:
        self.label = label
        self.stream = stream or sys.stderr
        self.width = width
        self.t0 = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_decile = -1

    def __call__(self, done: int, total: int) -> None:
        frac = done / total if total else 1.0
        elapsed = time.perf_counter() - self.t0
        eta = elapsed * (1 - frac) / frac if frac > 0 else float("nan")
        bar = "#" * int(round(frac * self.width))
        text = (f"{self.label} [{bar:<{self.width}s}] {done}/{total} {100 * frac:3.0f}% "
                f"elapsed {_hms(elapsed)} ETA {_hms(eta)}")
        if self.tty:
            self.stream.write("\r" + text)
            self.stream.flush()
        elif int(10 * frac) > self._last_decile:
            self._last_decile = int(10 * frac)
            self.stream.write(text + "\n")
            self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def _hms(seconds: float) -> str:
    if seconds != seconds:  # NaN: nothing done yet
        return "--:--"
    s = int(round(seconds))
    return f"{s // 60:d}:{s % 60:02d}" if s < 3600 else f"{s // 3600:d}:{s % 3600 // 60:02d}:{s % 60:02d}"
