"""Order spectra of rotor signals: resampling in shaft phase, windowed FFT and line picking (MODEL.md §12.3).

A signal sampled uniformly in *time* is interpolated onto a grid uniform in shaft *phase* φ, a whole number of
revolutions long, before the FFT. Each bin is then a fixed multiple of the running speed (an order, f/f_rot),
so a line stays sharp on a speed ramp too (computed order tracking). With ``n_revs`` revolutions the bins lie
at multiples of 1/n_revs, e.g. 0.47X falls exactly on a bin when n_revs is a multiple of 100.

Amplitudes are corrected for the window's coherent gain: a sinusoid of amplitude A at an order on a bin reads
A, and :func:`dominant_lines` recovers A and the exact order of a line that falls between bins.

Examples
--------
>>> phase = np.linspace(0.0, 2 * np.pi * 100, 20_001)
>>> x = 3e-5 * np.cos(phase) + 1e-5 * np.sin(0.47 * phase)
>>> orders, amp = order_spectrum(x, phase)
>>> [(round(o, 3), round(a * 1e6, 2)) for o, a in dominant_lines(orders, amp, n=2)]
[(1.0, 30.0), (0.47, 10.0)]
"""

from __future__ import annotations

from typing import Literal

import numpy as np

__all__ = ["Window", "dominant_lines", "full_spectrum", "order_spectrum", "resample_by_phase"]

Window = Literal["hann", "rect"]
_WINDOWS = ("hann", "rect")


def resample_by_phase(x: np.ndarray, phase_rad: np.ndarray, points_per_rev: int = 64
                      ) -> tuple[np.ndarray, np.ndarray, int]:
    """Interpolate ``x`` onto a grid uniform in shaft phase that covers whole revolutions.

    Parameters
    ----------
    x : numpy.ndarray
        Samples (real or complex), shape (N,), any unit.
    phase_rad : numpy.ndarray
        Shaft phase φ at the samples [rad], shape (N,), non-decreasing (the shaft never turns backwards).
    points_per_rev : int
        Grid points per revolution (>= 4); the spectrum then reaches order ``points_per_rev / 2``.

    Returns
    -------
    phase_grid : numpy.ndarray
        φ0 + 2π j / points_per_rev for j = 0 .. n_revs·points_per_rev − 1 [rad], with φ0 = ``phase_rad[0]``.
    x_grid : numpy.ndarray
        ``x`` linearly interpolated onto ``phase_grid``.
    n_revs : int
        Number of whole revolutions covered.

    Raises
    ------
    ValueError
        If the arrays differ in shape, the phase decreases or is not finite, or it spans less than one
        revolution.
    """
    x = np.asarray(x)
    phase = np.asarray(phase_rad, dtype=float)
    if x.ndim != 1 or x.shape != phase.shape:
        raise ValueError(f"x and phase_rad must be 1-D arrays of equal length, got {x.shape}, {phase.shape}")
    if int(points_per_rev) != points_per_rev or points_per_rev < 4:
        raise ValueError(f"points_per_rev must be an integer >= 4, got {points_per_rev!r}")
    if len(phase) < 2 or not np.all(np.isfinite(phase)) or np.any(np.diff(phase) < 0):
        raise ValueError("phase_rad must be finite and non-decreasing, with at least 2 samples")
    # The small allowance keeps a span of exactly n revolutions (up to rounding) from counting as n - 1.
    n_revs = int(np.floor((phase[-1] - phase[0]) / (2 * np.pi) + 1e-9))
    if n_revs < 1:
        raise ValueError("the signal must span at least one revolution of phase")
    ppr = int(points_per_rev)
    grid = phase[0] + 2 * np.pi * np.arange(n_revs * ppr) / ppr
    return grid, np.interp(grid, phase, x), n_revs


def _window(name: str, n: int) -> np.ndarray:
    if name not in _WINDOWS:
        raise ValueError(f"window must be one of {_WINDOWS}, got {name!r}")
    if name == "rect":
        return np.ones(n)
    # Periodic (DFT-even) Hann: its spectrum has exactly three non-zero bins, so a line on a bin leaks
    # only into its two neighbours, at half amplitude; that is what dominant_lines' interpolation assumes.
    return 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n) / n)


def _windowed_fft(x_grid: np.ndarray, window: str) -> tuple[np.ndarray, complex, float]:
    """FFT of the windowed, mean-removed signal; returns (X, weighted mean, window sum)."""
    w = _window(window, len(x_grid))
    gain = float(w.sum())
    # Removing the window-weighted mean makes the DC bin exactly zero, so a static offset (gravity sag)
    # cannot leak into the lowest orders; the mean itself is reported as the DC amplitude.
    mean = complex(np.sum(w * x_grid) / gain)
    X = np.fft.fft(w * (x_grid - (mean if np.iscomplexobj(x_grid) else mean.real)))
    return X, mean, gain


def order_spectrum(x: np.ndarray, phase_rad: np.ndarray, points_per_rev: int = 64, window: Window = "hann"
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum of a real signal against order (f / f_rot).

    Parameters
    ----------
    x : numpy.ndarray
        Real samples, shape (N,), e.g. a displacement [m].
    phase_rad : numpy.ndarray
        Shaft phase at the samples [rad], non-decreasing, spanning at least one revolution.
    points_per_rev : int
        Phase-grid points per revolution; the highest order is ``points_per_rev / 2``.
    window : {"hann", "rect"}
        Taper applied before the FFT.

    Returns
    -------
    orders : numpy.ndarray
        k / n_revs for k = 0 .. n_revs·points_per_rev / 2 [-].
    amplitude : numpy.ndarray
        Amplitude in the unit of ``x``: A cos(k φ + β) with k on a bin gives A at k; bin 0 holds the
        absolute value of the (window-weighted) mean.
    """
    x = np.asarray(x)
    if np.iscomplexobj(x):
        raise ValueError("order_spectrum takes a real signal; use full_spectrum for x + i y")
    _, xg, n_revs = resample_by_phase(x, phase_rad, points_per_rev)
    X, mean, gain = _windowed_fft(xg, window)
    n = len(xg)
    half = n // 2 + 1
    amp = 2.0 * np.abs(X[:half]) / gain
    if n % 2 == 0:
        amp[-1] /= 2.0  # the Nyquist bin has no mirror image to fold in
    amp[0] = abs(mean.real)
    return np.arange(half) / n_revs, amp


def full_spectrum(x: np.ndarray, y: np.ndarray, phase_rad: np.ndarray, points_per_rev: int = 64,
                  window: Window = "hann") -> tuple[np.ndarray, np.ndarray]:
    """Full (two-sided) spectrum of the orbit x + i y: positive orders whirl forward, negative backward.

    Parameters
    ----------
    x, y : numpy.ndarray
        Orbit coordinates, shape (N,), same unit (e.g. m); the spin turns +x towards +y (MODEL.md §2).
    phase_rad : numpy.ndarray
        Shaft phase at the samples [rad].
    points_per_rev : int
        Phase-grid points per revolution.
    window : {"hann", "rect"}
        Taper applied before the FFT.

    Returns
    -------
    orders : numpy.ndarray
        Increasing orders from −points_per_rev/2 to below +points_per_rev/2, step 1/n_revs [-].
    amplitude : numpy.ndarray
        Radius of each whirl component: the forward circle x = A cos kφ, y = A sin kφ gives A at +k, the
        backward circle x = A cos kφ, y = −A sin kφ gives A at −k, and a straight line of amplitude A gives
        A/2 at both. Order 0 holds the distance of the mean position from the origin.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.shape != y.shape:
        raise ValueError(f"x and y must have the same shape, got {x.shape} and {y.shape}")
    _, zg, n_revs = resample_by_phase(x + 1j * y, phase_rad, points_per_rev)
    Z, mean, gain = _windowed_fft(zg, window)
    n = len(zg)
    amp = np.abs(Z) / gain
    amp[0] = abs(mean)
    k = np.fft.fftfreq(n, 1.0 / n)  # integer bin numbers, negative for backward whirl
    order = np.argsort(k, kind="stable")
    return k[order] / n_revs, amp[order]


def _kernel(delta: float, window: str) -> float:
    """Magnitude of the window's spectrum ``delta`` bins off a line, relative to the on-bin value."""
    if window == "rect":
        return float(np.sinc(delta))
    return float(np.sinc(delta) / (1.0 - delta * delta))


def _offset(ratio: float, window: str) -> float:
    """Line offset (bins, in [0, 0.5]) from the ratio of the larger neighbour to the peak bin."""
    # Exact for an isolated line: Hann gives ratio = (1 + δ) / (2 − δ), rect gives ratio = δ / (1 − δ).
    d = (2.0 * ratio - 1.0) / (ratio + 1.0) if window == "hann" else ratio / (1.0 + ratio)
    return min(max(d, 0.0), 0.5)


def dominant_lines(orders: np.ndarray, amp: np.ndarray, n: int = 5, min_rel: float = 0.01, *,
                   window: Window = "hann", exclude_dc: bool = True) -> list[tuple[float, float]]:
    """The strongest spectral lines, with order and amplitude interpolated between bins.

    Parameters
    ----------
    orders : numpy.ndarray
        Evenly spaced, increasing orders, as returned by :func:`order_spectrum` or :func:`full_spectrum`.
    amp : numpy.ndarray
        Amplitudes at ``orders``.
    n : int
        At most this many lines are returned.
    min_rel : float
        Lines below ``min_rel`` times the largest bin (DC excluded) are dropped.
    window : {"hann", "rect"}
        The window the spectrum was computed with; it fixes the peak shape used for interpolation.
    exclude_dc : bool
        Skip the order-0 bin (the mean), which is not a vibration line.

    Returns
    -------
    list of (float, float)
        (order, amplitude) pairs, strongest first. Only strict local maxima count, so a line is reported once
        however much it leaks into its neighbours. For an isolated line the interpolation is exact (to
        O(1/N²)); lines closer than about two bins bias each other.
    """
    o = np.asarray(orders, dtype=float)
    a = np.asarray(amp, dtype=float)
    if o.ndim != 1 or o.shape != a.shape:
        raise ValueError(f"orders and amp must be 1-D arrays of equal length, got {o.shape} and {a.shape}")
    if window not in _WINDOWS:
        raise ValueError(f"window must be one of {_WINDOWS}, got {window!r}")
    if len(o) < 3:
        return []
    step = float(o[1] - o[0])
    dc = np.flatnonzero(np.isclose(o, 0.0, atol=1e-9 * abs(step))) if exclude_dc else np.array([], dtype=int)
    a_lines = a.copy()
    a_lines[dc] = 0.0  # the mean is neither a line nor a neighbour's leakage
    top = float(a_lines.max())
    if top <= 0.0:
        return []
    inner = np.arange(1, len(a) - 1)
    peak = inner[(a_lines[inner] > a_lines[inner - 1]) & (a_lines[inner] >= a_lines[inner + 1])
                 & (a_lines[inner] >= min_rel * top)]
    lines = []
    for k in peak:
        side = 1 if a_lines[k + 1] >= a_lines[k - 1] else -1
        delta = _offset(a_lines[k + side] / a_lines[k], window)
        lines.append((float(o[k] + side * delta * step), float(a_lines[k] / _kernel(delta, window))))
    lines.sort(key=lambda line: line[1], reverse=True)
    return lines[:n]
