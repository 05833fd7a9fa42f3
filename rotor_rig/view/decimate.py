"""Display decimation of a waveform: the smallest and the largest sample of each bin, in time order.

Drawn as a line, the points trace the envelope of the signal exactly at the bin resolution, so a peak is never
lost the way plain subsampling loses it (the classic min/max decimation of plotting and oscilloscopes).

>>> t = np.arange(8.0)
>>> minmax_envelope(t, np.array([0, 3, 1, -2, 5, 4, 0, 1.0]), 4)
(array([1., 3., 4., 6.]), array([ 3., -2.,  5.,  0.]))
"""

from __future__ import annotations

import numpy as np

__all__ = ["minmax_envelope"]


def minmax_envelope(t: np.ndarray, x: np.ndarray, bin_samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Two points per bin of ``bin_samples`` samples (its minimum and maximum, in the order they occur).

    Parameters
    ----------
    t, x : numpy.ndarray
        Shape (n,): times and samples; n must be a multiple of ``bin_samples`` (the caller keeps the rest
        for the next call).
    bin_samples : int
        Samples per display bin (>= 2; 1 returns the samples).

    Returns
    -------
    t_out, x_out : numpy.ndarray
        Shape (2 n / bin_samples,) (or (n,) for 1).
    """
    b = int(bin_samples)
    if b <= 1:
        return np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    n = len(x)
    if n % b:
        raise ValueError(f"{n} samples are not a whole number of bins of {b}")
    xb = np.asarray(x, dtype=float).reshape(-1, b)
    rows = np.arange(xb.shape[0])
    lo, hi = xb.argmin(axis=1), xb.argmax(axis=1)
    first, second = np.minimum(lo, hi), np.maximum(lo, hi)
    idx = np.empty((xb.shape[0], 2), dtype=np.int64)
    idx[:, 0] = rows * b + first
    idx[:, 1] = rows * b + second
    idx = idx.ravel()
    return np.asarray(t, dtype=float)[idx], np.asarray(x, dtype=float).ravel()[idx]
