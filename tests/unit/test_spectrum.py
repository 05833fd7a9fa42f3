"""Tests of rotor_rig.signal.spectrum against synthetic signals whose lines are known exactly."""

from __future__ import annotations

import numpy as np
import pytest

from rotor_rig.signal import dominant_lines, full_spectrum, order_spectrum, resample_by_phase
from rotor_rig.speed import RPM, SpeedProfile

PPR = 64


def grid_phase(n_revs: int, ppr: int = PPR) -> np.ndarray:
    """Phase samples on the resampling grid itself, so interpolation is exact and only the FFT is tested."""
    return 2 * np.pi * np.arange(n_revs * ppr + 1) / ppr


def time_phase(n_revs: float, samples_per_rev: int = 400) -> np.ndarray:
    """Phase samples at an unrelated rate, as a fixed-fs recording gives (interpolation error ~1e-5)."""
    return np.linspace(0.0, 2 * np.pi * n_revs, int(n_revs * samples_per_rev) + 1)


def line_at(orders: np.ndarray, amp: np.ndarray, order: float) -> float:
    return float(amp[np.argmin(np.abs(orders - order))])


# ----------------------------------------------------------------------------------------------------------
# order_spectrum


def test_on_bin_sinusoid_reads_its_amplitude() -> None:
    phase = grid_phase(20)
    x = 3.2e-5 * np.cos(3 * phase + 0.7)
    orders, amp = order_spectrum(x, phase)
    k = np.argmax(amp)
    assert orders[k] == pytest.approx(3.0)
    assert amp[k] == pytest.approx(3.2e-5, rel=1e-12)
    # Periodic Hann: the line leaks into its two neighbours at half amplitude and nowhere else.
    assert amp[k - 1] == pytest.approx(1.6e-5, rel=1e-12)
    assert amp[k + 1] == pytest.approx(1.6e-5, rel=1e-12)
    far = np.abs(np.arange(len(amp)) - k) > 1
    assert np.max(amp[far]) < 1e-18


def test_orders_are_multiples_of_one_over_whole_revolutions() -> None:
    phase = time_phase(10.7)  # 10 whole revolutions are used, the 0.7 left over is dropped
    orders, amp = order_spectrum(np.cos(phase), phase)
    assert orders[1] == pytest.approx(0.1)
    assert np.allclose(np.diff(orders), 0.1)
    assert orders[-1] == pytest.approx(PPR / 2)
    assert len(orders) == len(amp) == 10 * PPR // 2 + 1


def test_resample_covers_whole_revolutions() -> None:
    phase = time_phase(5.5) + 1.0
    grid, xg, n_revs = resample_by_phase(np.sin(phase), phase, 32)
    assert n_revs == 5
    assert grid[0] == phase[0]
    assert len(grid) == 5 * 32
    assert grid[-1] < phase[-1]
    assert np.allclose(xg, np.sin(grid), atol=1e-4)


def test_static_offset_is_dc_and_does_not_leak() -> None:
    phase = grid_phase(50)
    x = -6e-5 + 2e-5 * np.cos(phase)
    orders, amp = order_spectrum(x, phase)
    assert amp[0] == pytest.approx(6e-5, rel=1e-12)
    assert line_at(orders, amp, 1.0) == pytest.approx(2e-5, rel=1e-12)
    # Without the mean removal a Hann window would put half the offset into order 1/n_revs.
    assert amp[1] < 1e-18


def test_subsynchronous_pair_and_harmonic_are_separated() -> None:
    # 0.47X (oil whirl) next to 0.5X (period doubling), with 1X and 2X: 200 revolutions put all on bins.
    phase = time_phase(200, 256)
    truth = {1.0: 3.0e-4, 0.5: 4.0e-5, 0.47: 2.5e-5, 2.0: 1.5e-5}
    x = sum(a * np.cos(o * phase + o) for o, a in truth.items())
    orders, amp = order_spectrum(x, phase)
    lines = dominant_lines(orders, amp, n=10)
    assert [round(o, 6) for o, _ in lines] == [1.0, 0.5, 0.47, 2.0]
    for (order, a), (o_true, a_true) in zip(lines, truth.items(), strict=True):
        assert order == pytest.approx(o_true, abs=1e-6)
        assert a == pytest.approx(a_true, rel=1e-3)


def test_speed_ramp_keeps_order_lines_sharp() -> None:
    # A run-up from 1000 to 3000 rpm in 2 s, sampled at a fixed rate: each order is a chirp in time, but one
    # line in the order domain (computed order tracking).
    profile = SpeedProfile.from_knots([0.0, 2.0], [1000 * RPM, 3000 * RPM])
    t = np.arange(0.0, 2.0, 1.0 / 20_000)
    phase = profile.phase(t)
    x = 1e-4 * np.cos(2 * phase) + 3e-5 * np.sin(0.5 * phase)
    orders, amp = order_spectrum(x, phase)
    lines = dominant_lines(orders, amp, n=3)
    assert len(lines) == 2
    (o1, a1), (o2, a2) = lines
    assert (o1, o2) == (pytest.approx(2.0, abs=1e-3), pytest.approx(0.5, abs=1e-3))
    assert a1 == pytest.approx(1e-4, rel=2e-3)
    assert a2 == pytest.approx(3e-5, rel=2e-3)
    # The same signal against time frequency smears 2X over 33-100 Hz: no bin comes near the amplitude.
    w = np.hanning(len(x))
    time_amp = 2 * np.abs(np.fft.rfft(x * w)) / w.sum()
    assert time_amp.max() < 0.3 * 1e-4


# ----------------------------------------------------------------------------------------------------------
# dominant_lines


@pytest.mark.parametrize("window", ["hann", "rect"])
@pytest.mark.parametrize("order", [0.4734, 1.0, 2.5 + 1 / 256, 1.37])
def test_line_between_bins_is_interpolated_exactly(window: str, order: float) -> None:
    phase = grid_phase(64, 128)
    x = 2e-5 * np.cos(order * phase + 0.3)
    orders, amp = order_spectrum(x, phase, points_per_rev=128, window=window)
    (o, a), = dominant_lines(orders, amp, n=1, window=window)
    # Hann is exact up to O(1/N^2); the rectangular window's slow sidelobes let the mirror line at -order
    # bias a low-order line by about 1e-3.
    assert o == pytest.approx(order, abs=1e-6 if window == "hann" else 1e-4)
    assert a == pytest.approx(2e-5, rel=1e-5 if window == "hann" else 3e-3)


def test_dominant_lines_limits_and_threshold() -> None:
    phase = grid_phase(100)
    x = 1.0 * np.cos(phase) + 0.2 * np.cos(2 * phase) + 0.05 * np.cos(3 * phase) + 0.005 * np.cos(4 * phase)
    orders, amp = order_spectrum(x, phase)
    assert [round(o) for o, _ in dominant_lines(orders, amp)] == [1, 2, 3]  # 0.5 % < min_rel = 1 %
    assert [round(o) for o, _ in dominant_lines(orders, amp, min_rel=0.001)] == [1, 2, 3, 4]
    assert [round(o) for o, _ in dominant_lines(orders, amp, n=2)] == [1, 2]
    amplitudes = [a for _, a in dominant_lines(orders, amp, min_rel=0.0)]
    assert amplitudes == sorted(amplitudes, reverse=True)


def test_dc_is_not_a_line() -> None:
    phase = grid_phase(20)
    orders, amp = order_spectrum(5.0 + 0.1 * np.cos(2 * phase), phase)
    assert dominant_lines(orders, amp) == [(pytest.approx(2.0), pytest.approx(0.1))]
    assert dominant_lines(orders, np.zeros_like(amp)) == []


# ----------------------------------------------------------------------------------------------------------
# full_spectrum


def test_full_spectrum_separates_forward_and_backward_whirl() -> None:
    phase = time_phase(100, 256)
    # Forward 1X circle of 300 µm plus a backward 0.5X circle of 20 µm.
    x = 3e-4 * np.cos(phase) + 2e-5 * np.cos(0.5 * phase)
    y = 3e-4 * np.sin(phase) - 2e-5 * np.sin(0.5 * phase)
    orders, amp = full_spectrum(x, y, phase)
    assert np.all(np.diff(orders) > 0)
    assert orders[0] == pytest.approx(-PPR / 2)
    assert 0.0 in orders
    lines = dominant_lines(orders, amp, n=4)
    assert lines[0] == (pytest.approx(1.0, abs=1e-6), pytest.approx(3e-4, rel=1e-3))
    assert lines[1] == (pytest.approx(-0.5, abs=1e-6), pytest.approx(2e-5, rel=1e-3))
    assert line_at(orders, amp, -1.0) < 1e-3 * 3e-4


def test_full_spectrum_of_a_straight_line_splits_evenly() -> None:
    phase = grid_phase(30)
    orders, amp = full_spectrum(4e-5 * np.cos(2 * phase), np.zeros_like(phase), phase)
    assert line_at(orders, amp, 2.0) == pytest.approx(2e-5, rel=1e-12)
    assert line_at(orders, amp, -2.0) == pytest.approx(2e-5, rel=1e-12)


def test_full_spectrum_mean_position_is_order_zero() -> None:
    phase = grid_phase(10)
    orders, amp = full_spectrum(3e-5 + 0 * phase, -4e-5 + 0 * phase, phase)
    assert line_at(orders, amp, 0.0) == pytest.approx(5e-5, rel=1e-12)


# ----------------------------------------------------------------------------------------------------------
# Input errors


@pytest.mark.parametrize(
    ("x", "phase", "match"),
    [
        (np.zeros(10), np.linspace(0, 1, 10), "at least one revolution"),
        (np.zeros(10), np.linspace(20, 0, 10), "non-decreasing"),
        (np.zeros(10), np.linspace(0, 20, 11), "equal length"),
        (np.zeros(10), np.full(10, np.nan), "finite"),
    ],
)
def test_bad_phase_is_rejected(x: np.ndarray, phase: np.ndarray, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        order_spectrum(x, phase)


def test_bad_arguments_are_rejected() -> None:
    phase = grid_phase(4)
    with pytest.raises(ValueError, match="real signal"):
        order_spectrum(np.exp(1j * phase), phase)
    with pytest.raises(ValueError, match="window"):
        order_spectrum(np.cos(phase), phase, window="blackman")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="points_per_rev"):
        order_spectrum(np.cos(phase), phase, points_per_rev=2)
    with pytest.raises(ValueError, match="same shape"):
        full_spectrum(np.cos(phase), np.sin(phase[:-1]), phase)
