"""`Pacer`: when each chunk is due on the wall clock, at a real-time factor (pure arithmetic, no timer).

A chunk is published at the wall-clock instant its last sample stands for, as a DAQ delivers a block once it
is acquired; it is late when published more than `LATE_TOLERANCE` chunk periods after that instant (timer
wake-up jitter is not lateness). The simulator node's timer wakes `TICKS_PER_CHUNK` times per chunk period.
"""

from __future__ import annotations

LATE_TOLERANCE = 0.5  # chunk periods a publication may trail its due instant (timer wake-up jitter)
TICKS_PER_CHUNK = 4  # timer wake-ups per chunk period: publication jitter <= a quarter period


class Pacer:
    """The publication schedule of chunks of ``chunk_s`` (s) at ``rtf`` simulated seconds per wall second.

    `anchor` restarts it: the next chunk to publish is due one chunk period (at the pace) later. All times
    are wall-clock seconds of one monotonic clock, passed in.
    """

    def __init__(self, chunk_s: float, rtf: float) -> None:
        self.chunk_s, self.rtf = chunk_s, rtf
        self.wall0_s, self.chunk0 = 0.0, 0
        self._mark = (0.0, 0.0)  # (wall time, simulation time) the measured pace is counted from

    def anchor(self, now_s: float, next_index: int, t_sim_s: float) -> None:
        """Chunk ``next_index`` is due one chunk period after ``now_s``; the measured pace counts from
        ``t_sim_s`` (s, simulation time published) at ``now_s``."""
        self.wall0_s, self.chunk0 = now_s, next_index
        self._mark = (now_s, t_sim_s)

    def measured_rtf(self, now_s: float, t_sim_s: float) -> float:
        """Simulated seconds per wall second since the last anchor or call (0 if no wall time passed)."""
        wall0, sim0 = self._mark
        self._mark = (now_s, t_sim_s)
        return (t_sim_s - sim0) / (now_s - wall0) if now_s > wall0 else 0.0

    def due_s(self, k: int) -> float:
        """Wall time at which chunk ``k`` is due: when its last sample's time has come (rtf > 0)."""
        return self.wall0_s + (k - self.chunk0 + 1) * self.chunk_s / self.rtf

    def is_late(self, k: int, published_s: float) -> bool:
        """Whether chunk ``k`` published at ``published_s`` is late (rtf > 0)."""
        return published_s - self.due_s(k) > LATE_TOLERANCE * self.chunk_s / self.rtf

    def timer_period_ns(self) -> int:
        """The waking period of the pacing timer (ns); 0 at rtf 0 (as fast as possible)."""
        return int(self.chunk_s / self.rtf / TICKS_PER_CHUNK * 1e9) if self.rtf > 0 else 0
