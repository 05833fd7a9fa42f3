"""The 0–1 test for chaos, correlation method (Gottwald & Melbourne 2004, 2009; MODEL.md §12.5 step 2a).

The series φ(j) drives a planar random walk p_c(n) + i q_c(n) = Σ_{j≤n} φ(j) e^{ijc}. For a regular
(periodic or quasi-periodic) series the walk stays bounded; for a chaotic one it diffuses. The growth rate
of its mean-square displacement D_c(n) against n is measured by the correlation coefficient K_c of D_c(n)
with n, and K = median over random c: K ≈ 0 regular, K ≈ 1 chaotic.

References
----------
G. A. Gottwald, I. Melbourne, "A new test for chaos in deterministic systems", Proc. R. Soc. Lond. A 460
(2004) 603–611. G. A. Gottwald, I. Melbourne, "On the implementation of the 0–1 test for chaos", SIAM J.
Appl. Dyn. Syst. 8 (2009) 129–145.
"""

from __future__ import annotations

import numpy as np

from ._arrays import as_series

__all__ = ["MIN_SERIES", "zero_one_test"]

MIN_SERIES = 100
"""Shortest series accepted: n_cut = N/10 then gives 10 lags to correlate (MODEL.md: 200, ideally 500)."""


def zero_one_test(series: np.ndarray, n_c: int = 100, seed: int = 0, *,
                  c_range: tuple[float, float] = (np.pi / 5, 4 * np.pi / 5)) -> float:
    """Gottwald–Melbourne K of a scalar series (correlation method).

    Parameters
    ----------
    series : numpy.ndarray
        Observable sampled once per iteration, shape (N,), any unit: e.g. the Poincaré x of Disk 2 [m], one
        value per revolution (not an oversampled time series, which reads as regular).
    n_c : int
        Number of random frequencies c.
    seed : int
        Seed of the generator that draws c; the result is a deterministic function of (series, n_c, seed).
    c_range : (float, float)
        Interval of c [rad]. Gottwald & Melbourne (2009) keep c away from 0 and π, where the walk
        resonates with a mean or a period-2 component; (π/5, 4π/5) is their choice.

    Returns
    -------
    float
        K = median_c corr(n, D_c(n)) over n = 1 .. n_cut, n_cut = N // 10; in [−1, 1], near 0 for a regular
        series and near 1 for a chaotic one (MODEL.md: K > 0.8 chaotic, K < 0.2 regular). A series that is
        constant to rounding gives 0.

    Raises
    ------
    ValueError
        If the series has fewer than :data:`MIN_SERIES` samples, is not 1-D or not finite, or a parameter
        is out of range.

    Notes
    -----
    Gottwald & Melbourne (2009) remove the bounded oscillatory term
    V_osc = (E φ)² (1 − cos nc) / (1 − cos c) from the mean-square displacement M_c(n). Here the sample mean
    is subtracted from φ before the walk is formed, which removes that term at its source (E φ = 0) and
    also the cross term between the mean and the fluctuation. It matters numerically: a Poincaré x carries
    the static sag, often much larger than the vibration, and V_osc would otherwise cancel against M_c at
    the size of that mean. M_c(n) = mean over j = 1 .. N − n of |z(j + n) − z(j)|² is computed for all n at
    once from running sums of |z|² and one FFT autocorrelation per c: O(N log N) time per c, and memory of
    order 100·n_c·N bytes (10 MB for 1000 points).

    Like every test on a finite record, K cannot tell chaos from noise: white noise gives K ≈ 1, and so does
    the rounding noise of a converged periodic orbit. Apply it after the period test (MODEL.md §12.5 order).
    """
    phi = as_series(series, "series", MIN_SERIES, "the 0–1 test (n_cut = N/10 lags)")
    if int(n_c) != n_c or n_c < 1:
        raise ValueError(f"n_c must be an integer >= 1, got {n_c!r}")
    lo, hi = (float(c) for c in c_range)
    if not 0.0 < lo < hi < np.pi:
        raise ValueError(f"c_range must satisfy 0 < low < high < π, got {c_range!r}")
    scale = float(np.max(np.abs(phi)))
    if np.ptp(phi) <= 16 * np.finfo(float).eps * scale:
        return 0.0  # no fluctuation beyond rounding: the walk is a pure oscillation, regular by definition

    n = len(phi)
    n_cut = n // 10
    c = np.random.default_rng(seed).uniform(lo, hi, int(n_c))
    psi = phi - phi.mean()
    j = np.arange(1, n + 1)
    z = np.cumsum(psi * np.exp(1j * np.outer(c, j)), axis=1)  # p_c + i q_c, shape (n_c, N)

    # Σ_{j<N−m} |z_{j+m} − z_j|² = Σ_{j≥m} |z_j|² + Σ_{j<N−m} |z_j|² − 2 Re Σ_j z_{j+m} conj(z_j).
    a = np.abs(z) ** 2
    cum = np.cumsum(a, axis=1)
    lags = np.arange(1, n_cut + 1)
    tail = cum[:, -1:] - cum[:, lags - 1]
    head = cum[:, n - lags - 1]
    f = np.fft.fft(z, 2 * n, axis=1)  # zero padding to 2N makes the circular correlation linear
    cross = np.fft.ifft(np.abs(f) ** 2, axis=1)[:, lags].real
    m = (tail + head - 2.0 * cross) / (n - lags)

    xi = lags - lags.mean()
    dm = m - m.mean(axis=1, keepdims=True)
    norm = np.sqrt(np.sum(xi * xi) * np.sum(dm * dm, axis=1))
    k_c = np.divide(dm @ xi, norm, out=np.zeros(len(c)), where=norm > 0)
    return float(np.median(k_c))
