"""Cascade (waterfall) of full order spectra against speed.

Every ``window_revs`` revolutions of an X/Y plane, phase-resampled (`RevolutionTracker`), make one full
spectrum (`rotor_rig.signal.spectrum.full_spectrum`: positive orders whirl forward, negative backward), kept
for orders in [−max_order, max_order]. The row goes into the speed bin of the window's mean speed, so the
cascade is an image with one row per ``bin_rpm`` of speed (the latest window in each bin), as a cascade plot
of a run-up or coast-down reads; rows no window reached are zero. Order 0 (the mean position, which the
centerline view shows) is set to 0.
"""

from __future__ import annotations

import numpy as np

from rotor_rig.signal.spectrum import full_spectrum

__all__ = ["Cascade"]


class Cascade:
    """The cascade of one plane.

    Parameters
    ----------
    lo_rpm, hi_rpm, bin_rpm : float
        Speed axis: rows for [lo, lo + bin), ..., up to hi (rpm).
    points_per_rev : int
        Phase-grid points per revolution of the samples fed.
    window_revs : int
        Revolutions per spectrum (order resolution 1 / window_revs).
    max_order : float
        Largest |order| kept.
    """

    def __init__(self, lo_rpm: float, hi_rpm: float, bin_rpm: float = 100.0, points_per_rev: int = 64,
                 window_revs: int = 8, max_order: float = 4.0) -> None:
        self.lo_rpm, self.bin_rpm = float(lo_rpm), float(bin_rpm)
        self.n_rows = max(1, int(np.ceil((hi_rpm - lo_rpm) / bin_rpm)))
        self.ppr, self.window = int(points_per_rev), int(window_revs)
        n = self.ppr * self.window
        orders = np.fft.fftshift(np.fft.fftfreq(n, d=1.0 / self.ppr))
        self.keep = np.abs(orders) <= max_order + 1e-9
        self.orders = orders[self.keep]
        self.image = np.zeros((self.n_rows, self.orders.size), dtype=np.float32)
        self._phase = 2 * np.pi * np.arange(n + 1) / self.ppr
        self._x: list[np.ndarray] = []
        self._y: list[np.ndarray] = []
        self._rpm: list[float] = []
        self._rows_seen = (self.n_rows, -1)

    def feed(self, x: np.ndarray, y: np.ndarray, speed_rpm: float) -> tuple[float, np.ndarray] | None:
        """One revolution of rig-frame x, y (shape (points_per_rev,)); returns (mean speed (rpm), spectrum
        row) when a window completes, else None."""
        self._x.append(x)
        self._y.append(y)
        self._rpm.append(float(speed_rpm))
        if len(self._x) < self.window:
            return None
        # One point past the window closes the phase span (full_spectrum resamples whole revolutions).
        xs = np.concatenate([*self._x, self._x[-1][-1:]])
        ys = np.concatenate([*self._y, self._y[-1][-1:]])
        rpm = float(np.mean(self._rpm))
        self._x, self._y, self._rpm = [], [], []
        orders, amp = full_spectrum(xs, ys, self._phase, points_per_rev=self.ppr)
        row = amp[self.keep].astype(np.float32)  # orders come sorted, as self.orders
        row[self.orders == 0] = 0.0  # the mean position (the centerline view's) would swamp the colours
        i = int((rpm - self.lo_rpm) // self.bin_rpm)
        if 0 <= i < self.n_rows:
            self.image[i] = row
            self._rows_seen = (min(self._rows_seen[0], i), max(self._rows_seen[1], i))
        return rpm, row

    def seen(self) -> tuple[np.ndarray, float, float]:
        """The rows from the lowest to the highest speed bin reached, and that speed range (rpm):
        (image, lo_rpm, hi_rpm); an empty image before the first window."""
        lo, hi = self._rows_seen
        if hi < lo:
            return self.image[:0], self.lo_rpm, self.lo_rpm
        return (self.image[lo:hi + 1], self.lo_rpm + lo * self.bin_rpm,
                self.lo_rpm + (hi + 1) * self.bin_rpm)
