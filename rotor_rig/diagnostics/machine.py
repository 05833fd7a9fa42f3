"""The machine stage of the monitor: one revolution of every plane at once, for the conditions that are judged
over the whole machine (unbalance change, preload, crack), their settings, and the window statistics they
share.

For each revolution in which every plane was analysed, the monitor builds a `MachineRevolution`: per probe
the 1X and 2X vectors of the synchronous fit and the scatter that the probe noise alone gives a vector of
one revolution; per plane the centerline, the flattening of the 1X orbit and the rub indicator's own
evidence. A `Reference` is the mean state of a run of steady revolutions; the detectors compare windows of
revolutions with each other or with a reference, each difference against a threshold that is the larger
of a relative change and a multiple of the noise scatter of the difference (`change_threshold`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["MachineRevolution", "MachineSettings", "Reference", "bending", "change_threshold", "flattening",
           "is_steady", "vector_noise"]


@dataclass(frozen=True)
class MachineSettings:
    """Thresholds of the machine conditions (dimensionless unless a unit is given).

    Attributes
    ----------
    speed_tol : float
        Revolutions are steady when their speeds lie within this fraction of their mean.
    noise_k : float
        A change counts only beyond this many standard deviations of its noise scatter.
    step_before, step_gap, step_after : int
        Unbalance change: revolutions before the step, skipped across it (the transient), and after it.
    step_rel : float
        The 1X step must be at least this fraction of the 1X vector before it, at every probe.
    step_floor_m : float
        And at least this (m).
    step_drift : float
        The 1X vector may move by at most this fraction of the step within the window before the step and
        within the window after it (a step, not a drift) ...
    step_jump : float
        ... and two consecutive revolutions (the one it falls in, and the next) at least this fraction.
    reference_revs : int
        Steady revolutions that make a reference (preload, crack).
    reference_speed_tol : float
        A reference applies while the speed stays within this fraction of its speed.
    average_revs : int
        Revolutions averaged for the current state compared with a reference.
    preload_on, preload_off : float
        Preload: bearing centerline shift from the reference that raises / clears it, as fractions of the
        bearing clearance.
    preload_2x_rise : float
        With the shift, the 2X at that bearing must rise by this factor ...
    preload_flattening : float
        ... or its 1X orbit flatten by this much (1 − minor/major).
    preload_bending : float
        And the other planes must have moved with the journals along a straight line, to within this
        fraction of the largest journal shift: a radial load at a journal moves the shaft as a whole, a
        force on a disk (a rub) bends it.
    crack_2x_rel : float
        Crack at constant speed: the 2X change must be at least this fraction of the 2X reference
        amplitude ...
    crack_2x_floor_m : float
        ... and at least this (m).
    crack_dominance : float
        And its relative size at least this many times the largest relative 1X change: a crack changes the
        2X forcing, an unbalance change or a rub the 1X response first.
    runup_low, runup_mid : tuple of float
        Crack on a run-up: speed bands, as fractions of the speed where 2X meets the first critical, where
        the 2X is measured below the resonance.
    runup_peak : tuple of float
        The band where the crack's 2X resonance must peak.
    runup_floor_m : float
        The 2X in the low band must be at least this (m) ...
    runup_growth : float
        ... and grow from the low band to the middle band by at most this fraction of the square of the 1X
        growth: a breathing crack's 2X forcing is the static sag, constant in speed, while the 2X of a
        nonlinear film grows as the square of the 1X orbit.
    runup_peak_ratio : float
        The 2X resonance peak is at least this many times the low-band 2X.
    rub_evidence : float
        A revolution of any plane whose rub signatures (radius, nonsync, fractional, reverse) reach this
        is no evidence for a machine condition.
    n_on, n_off : int
        Revolutions to raise / clear a preload or a constant-speed crack.
    """

    speed_tol: float = 0.005
    noise_k: float = 6.0
    step_before: int = 8
    step_gap: int = 2
    step_after: int = 4
    step_rel: float = 0.05
    step_floor_m: float = 0.2e-6
    step_drift: float = 0.3
    step_jump: float = 0.6
    reference_revs: int = 16
    reference_speed_tol: float = 0.01
    average_revs: int = 4
    preload_on: float = 0.1
    preload_off: float = 0.05
    preload_2x_rise: float = 1.25
    preload_flattening: float = 0.05
    preload_bending: float = 0.25
    crack_2x_rel: float = 0.4
    crack_2x_floor_m: float = 0.2e-6
    crack_dominance: float = 5.0
    runup_low: tuple[float, float] = (0.42, 0.48)
    runup_mid: tuple[float, float] = (0.58, 0.64)
    runup_peak: tuple[float, float] = (0.85, 1.15)
    runup_floor_m: float = 0.2e-6
    runup_growth: float = 0.6
    runup_peak_ratio: float = 3.0
    rub_evidence: float = 0.8
    n_on: int = 3
    n_off: int = 5


@dataclass(frozen=True)
class MachineRevolution:
    """One revolution of every plane.

    Attributes
    ----------
    revolution : int
    t_open_s : float
        Its opening keyphasor instant (s).
    speed_rpm : float
    probes : tuple of str
        The channels, X then Y of each plane in `planes` order.
    v1, v2 : numpy.ndarray
        Shape (n_probes,), complex: the 1X and 2X vectors (m).
    noise : numpy.ndarray
        Shape (n_probes,): the scatter (m) that the probe's non-synchronous content gives one
        revolution's vector (`vector_noise`).
    planes : tuple of str
    bearing : numpy.ndarray
        Shape (n_planes,), bool: the plane measures a journal (its probes are at a bearing node).
    axial_m : numpy.ndarray
        Shape (n_planes,): the plane's position along the shaft (m).
    centerline : numpy.ndarray
        Shape (n_planes,), complex: x + i y of the mean shaft position (m).
    flattening : numpy.ndarray
        Shape (n_planes,): 1 − minor/major of the plane's 1X orbit.
    amp_2x : numpy.ndarray
        Shape (n_planes,): the larger 2X amplitude of the plane's two probes (m).
    rub_evidence : float
        The largest rub signature over the planes that a rub alone gives (radius, nonsync, fractional,
        reverse; 1 = at its threshold).
    rub_active : bool
        Whether a plane has rub raised.
    """

    revolution: int
    t_open_s: float
    speed_rpm: float
    probes: tuple[str, ...]
    v1: np.ndarray
    v2: np.ndarray
    noise: np.ndarray
    planes: tuple[str, ...]
    bearing: np.ndarray
    axial_m: np.ndarray
    centerline: np.ndarray
    flattening: np.ndarray
    amp_2x: np.ndarray
    rub_evidence: float
    rub_active: bool


@dataclass(frozen=True)
class Reference:
    """The mean state of a run of steady revolutions (`Reference.of`)."""

    speed_rpm: float
    v1: np.ndarray
    v2: np.ndarray
    noise: np.ndarray  # scatter of one revolution's vector, per probe (m)
    n: int
    centerline: np.ndarray
    flattening: np.ndarray
    amp_2x: np.ndarray

    @staticmethod
    def of(revs: Sequence[MachineRevolution]) -> Reference:
        return Reference(speed_rpm=float(np.mean([r.speed_rpm for r in revs])), v1=mean(revs, "v1"),
                         v2=mean(revs, "v2"), noise=rms(revs, "noise"), n=len(revs),
                         centerline=mean(revs, "centerline"), flattening=mean(revs, "flattening"),
                         amp_2x=mean(revs, "amp_2x"))

    def applies(self, speed_rpm: float, tol: float) -> bool:
        return abs(speed_rpm / self.speed_rpm - 1.0) <= tol


def mean(revs: Sequence[MachineRevolution], name: str) -> np.ndarray:
    """Mean of a per-revolution array over ``revs``."""
    return np.mean([getattr(r, name) for r in revs], axis=0)


def rms(revs: Sequence[MachineRevolution], name: str) -> np.ndarray:
    return np.sqrt(np.mean([np.abs(getattr(r, name)) ** 2 for r in revs], axis=0))


def is_steady(revs: Sequence[MachineRevolution], tol: float) -> bool:
    """Whether the speeds of ``revs`` lie within ``tol`` of their mean."""
    s = np.array([r.speed_rpm for r in revs])
    return bool(len(s)) and float(np.ptp(s)) <= tol * float(np.mean(s))


def vector_noise(residual_rms: np.ndarray, n_samples: int) -> np.ndarray:
    """Standard deviation of a harmonic vector fitted over one revolution of ``n_samples`` samples whose
    non-synchronous part has RMS ``residual_rms``: white noise of variance σ² gives each of the two
    quadrature coefficients the variance 2σ²/n, so |ΔV| has the scatter σ·sqrt(2/n) per component pair."""
    return np.asarray(residual_rms, dtype=float) * np.sqrt(2.0 / max(int(n_samples), 1))


def change_threshold(ref: np.ndarray, noise_a: np.ndarray, n_a: int, noise_b: np.ndarray, n_b: int, *,
                     rel: float, k: float, floor: float) -> np.ndarray:
    """Per probe, the smallest change between two window means (n_a and n_b revolutions with per-revolution
    scatter noise_a, noise_b) that counts: the largest of ``rel`` × |ref|, ``k`` noise deviations of the
    difference, and ``floor``."""
    sigma = np.sqrt(noise_a ** 2 / max(n_a, 1) + noise_b ** 2 / max(n_b, 1))
    return np.maximum(np.maximum(rel * np.abs(ref), k * sigma), floor)


def bending(shift: np.ndarray, axial_m: np.ndarray, journal: np.ndarray) -> float | None:
    """Largest distance (m) of a non-journal plane's centerline shift from the straight line through the
    shifts of the two outermost journal planes (interpolated or extrapolated along the shaft); None with
    fewer than two journal planes or no other plane."""
    j = np.flatnonzero(journal)
    o = np.flatnonzero(~journal)
    if len(j) < 2 or not len(o):
        return None
    a, b = j[np.argmin(axial_m[j])], j[np.argmax(axial_m[j])]
    if axial_m[b] == axial_m[a]:
        return None
    w = (axial_m[o] - axial_m[a]) / (axial_m[b] - axial_m[a])
    line = shift[a] + (shift[b] - shift[a]) * w
    return float(np.max(np.abs(shift[o] - line)))


def flattening(v_x: complex, v_y: complex) -> float:
    """1 − minor/major of the 1X orbit x = Re(v_x e^{iφ}), y = Re(v_y e^{iφ}) (0 for a circle, 1 for a
    line)."""
    fwd = abs(v_x + 1j * v_y) / 2
    rev = abs(np.conj(v_x) + 1j * np.conj(v_y)) / 2
    return float(1.0 - abs(fwd - rev) / (fwd + rev)) if fwd + rev > 0 else 0.0
