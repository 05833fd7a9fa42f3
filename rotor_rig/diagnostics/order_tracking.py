"""Synchronous order tracking: per revolution 1X / 2X vectors, peak-to-peak, DC and shaft centerline.

A revolution runs from one keyphasor instant to the next. The shaft phase inside it is the quadratic through
the three keyphasor instants t_{k-1}, t_k, t_{k+1} (φ = 2π(k−1), 2πk, 2π(k+1)), exact at constant speed and
on a constant-acceleration ramp; for the first revolution, with no earlier pulse, it is linear
(`rotor_rig.signal.revolutions.revolution_phase`, which cuts the samples of a revolution too).

Each probe's samples over the revolution are fitted by least squares with
``c0 + Σ_{h=1..H} (a_h cos hφ + b_h sin hφ)``: a synchronous DFT over exactly one revolution, which it equals
for samples uniform in phase, and exact (to rounding) for a band-limited periodic signal whatever the speed
ramp or sampling. From ``a_h cos hφ + b_h sin hφ = A_h cos(hφ − θ_h)``:

* amplitude A_h (0-peak, in the unit of the signal);
* phase lag θ_h in [0, 360) deg, the Bently convention: the positive peak of the filtered hX signal comes θ_h
  degrees (of the hX cycle) of rotation after the keyphasor pulse; it grows against rotation;
* DC = c0, the mean over the revolution in phase.

Centerline: a probe at angle a reads ``d = x cos a + y sin a`` (`rotor_rig.probes`), so the DC of an X/Y pair
gives the shaft's mean position by the 2×2 solve :func:`centerline`.

Examples
--------
>>> phi = np.linspace(0.0, 2 * np.pi, 400, endpoint=False)
>>> rev = fit_revolution(3e-5 * np.cos(phi - np.deg2rad(40.0))[None, :], phi)
>>> round(float(rev.amp[0, 0]) * 1e6, 6), round(float(rev.phase_deg[0, 0]), 6)
(30.0, 40.0)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..signal.revolutions import revolution_phase

__all__ = ["N_HARMONICS", "RevolutionFit", "centerline", "fit_revolution", "revolution_phase"]

N_HARMONICS = 8
"""Harmonics in the least-squares basis; those above 2X are fitted only so they do not bias 1X and 2X."""


@dataclass(frozen=True)
class RevolutionFit:
    """Synchronous fit of one revolution, per channel.

    Attributes
    ----------
    amp : numpy.ndarray
        Shape (n_channels, H): 0-peak amplitude of harmonics 1..H (unit of the signal).
    phase_deg : numpy.ndarray
        Shape (n_channels, H): phase lag of each harmonic, in [0, 360) deg (Bently convention).
    vector : numpy.ndarray
        Shape (n_channels, H), complex: A_h exp(−iθ_h) = a_h − i b_h, the hX vector.
    dc : numpy.ndarray
        Shape (n_channels,): mean over the revolution (c0).
    pp : numpy.ndarray
        Shape (n_channels,): overall peak-to-peak of the raw samples.
    residual_rms : numpy.ndarray
        Shape (n_channels,): RMS of what the fit leaves: non-synchronous content and harmonics above H.
    """

    amp: np.ndarray
    phase_deg: np.ndarray
    vector: np.ndarray
    dc: np.ndarray
    pp: np.ndarray
    residual_rms: np.ndarray

    def rows(self, first: int, second: int) -> RevolutionFit:
        """The fit of two channels only, in that order (views when they are adjacent, else copies)."""
        c = slice(first, first + 2) if second == first + 1 else [first, second]
        return RevolutionFit(amp=self.amp[c], phase_deg=self.phase_deg[c], vector=self.vector[c],
                             dc=self.dc[c], pp=self.pp[c], residual_rms=self.residual_rms[c])


def fit_revolution(x: np.ndarray, phase_rad: np.ndarray, n_harmonics: int = N_HARMONICS) -> RevolutionFit:
    """Least-squares synchronous fit of one revolution of samples.

    Parameters
    ----------
    x : numpy.ndarray
        Shape (n_channels, n_samples): the samples inside one revolution, any unit.
    phase_rad : numpy.ndarray
        Shape (n_samples,): shaft phase at the samples (rad), 0 at the keyphasor that opens the revolution.
    n_harmonics : int
        H, harmonics in the basis; needs n_samples >= 2H + 1 (else fewer are used).

    Returns
    -------
    RevolutionFit
    """
    x = np.atleast_2d(np.asarray(x, dtype=float))
    phi = np.asarray(phase_rad, dtype=float)
    n = phi.size
    H = max(1, min(int(n_harmonics), (n - 1) // 2))
    h = np.arange(1, H + 1)
    arg = np.outer(phi, h)
    basis = np.empty((n, 2 * H + 1))
    basis[:, 0] = 1.0
    basis[:, 1::2] = np.cos(arg)
    basis[:, 2::2] = np.sin(arg)
    # Normal equations: over a whole revolution the basis is nearly orthogonal (Gram matrix ≈ diag(n, n/2,
    # ...)), so they are as accurate as a QR here and several times cheaper.
    try:
        coef = np.linalg.solve(basis.T @ basis, basis.T @ x.T)
    except np.linalg.LinAlgError:  # degenerate phases (a revolution of a few samples): least squares
        coef = np.linalg.lstsq(basis, x.T, rcond=None)[0]
    resid = x.T - basis @ coef
    a, b = coef[1::2].T, coef[2::2].T
    vec = a - 1j * b
    return RevolutionFit(amp=np.abs(vec), phase_deg=np.mod(np.degrees(np.arctan2(b, a)), 360.0), vector=vec,
                         dc=coef[0].copy(), pp=np.ptp(x, axis=1),
                         residual_rms=np.sqrt(np.mean(resid * resid, axis=0)))


def centerline(d_x: float, d_y: float, angle_x_deg: float, angle_y_deg: float) -> tuple[float, float]:
    """Shaft position (x, y) from the readings of two probes: solve ``d = x cos a + y sin a`` for both.

    >>> [round(v, 12) for v in centerline(np.sqrt(0.5) * (-1 + 2), np.sqrt(0.5) * (1 + 2), 135.0, 45.0)]
    [1.0, 2.0]
    """
    ax, ay = np.radians(angle_x_deg), np.radians(angle_y_deg)
    det = np.cos(ax) * np.sin(ay) - np.sin(ax) * np.cos(ay)
    if abs(det) < 1e-6:
        raise ValueError(f"probes at {angle_x_deg} and {angle_y_deg} deg are parallel: no centerline")
    x = (d_x * np.sin(ay) - d_y * np.sin(ax)) / det
    y = (np.cos(ax) * d_y - np.cos(ay) * d_x) / det
    return float(x), float(y)
