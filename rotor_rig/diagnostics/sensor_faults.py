"""Sensor and acquisition faults: they make an analysis impossible, so they are reported, never analysed.

Each check is a small pure function; the monitor turns a failed check into a ``sensor_fault`` event and skips
the analysis of the affected revolutions (and planes), so a fault can never read as a machine condition.

* blocks: ``first_sample_index`` not contiguous with the previous block (a gap, or an overlapping or
  out-of-order block, which is dropped);
* data: NaN or inf samples in a channel;
* keyphasor: no pulse for more than 1.5 expected revolutions, or pulses too close (a spurious pulse);
* speed: below the lowest speed that can be analysed.
"""

from __future__ import annotations

import numpy as np

__all__ = ["KEYPHASOR_GAP_FACTOR", "MIN_SPEED_RPM", "block_gap", "keyphasor_interval_fault",
           "nonfinite_channels", "speed_fault"]

KEYPHASOR_GAP_FACTOR = 1.5
"""A pulse interval above this many expected revolutions means a lost pulse."""
KEYPHASOR_SHORT_FACTOR = 0.5
"""A pulse interval below this many expected revolutions means a spurious pulse."""
MIN_SPEED_RPM = 60.0
"""Below this speed the revolutions are too long and too few to analyse (1 rev/s)."""


def block_gap(expected_index: int | None, first_sample_index: int) -> int:
    """Missing samples before a block: > 0 a gap, < 0 an overlap or out-of-order block, 0 contiguous."""
    return 0 if expected_index is None else int(first_sample_index) - int(expected_index)


def nonfinite_channels(data: np.ndarray) -> np.ndarray:
    """Boolean per channel: the channel has a NaN or inf sample."""
    return ~np.all(np.isfinite(data), axis=1)


def keyphasor_interval_fault(interval_s: float, expected_s: float | None) -> str | None:
    """Why a keyphasor interval cannot be one revolution, or None if it can.

    >>> keyphasor_interval_fault(0.061, 0.03), keyphasor_interval_fault(0.031, 0.03)
    ('no keyphasor pulse for 2.03 expected revolutions', None)
    """
    if expected_s is None or not np.isfinite(expected_s) or expected_s <= 0:
        return None
    r = interval_s / expected_s
    if r > KEYPHASOR_GAP_FACTOR:
        return f"no keyphasor pulse for {r:.2f} expected revolutions"
    if r < KEYPHASOR_SHORT_FACTOR:
        return f"spurious keyphasor pulse ({r:.2f} expected revolutions)"
    return None


def speed_fault(speed_rpm: float | None, min_speed_rpm: float = MIN_SPEED_RPM) -> str | None:
    """Why the speed rules out the analysis, or None."""
    if speed_rpm is None:
        return None
    if not np.isfinite(speed_rpm):
        return "speed reading not finite"
    if speed_rpm < min_speed_rpm:
        return f"speed {speed_rpm:.0f} rpm below {min_speed_rpm:.0f} rpm: too low to analyse"
    return None
