"""Craig–Bampton reduction of the lateral model (MODEL.md §11.2; Craig & Bampton 1968).

Boundary DOFs stay physical (x, y at the bearing and rub nodes, where the nonlinear forces act); the
interior is represented by static constraint modes Ψ = −K_ii⁻¹ K_ib plus the fixed-interface normal modes
below a cut-off frequency. T = [[I, 0], [Ψ, Φ_i]] maps reduced coordinates η to physical ones, q = T η.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .arrays import readonly


@dataclass(frozen=True)
class CraigBampton:
    """Result of `craig_bampton`.

    Attributes
    ----------
    T : numpy.ndarray
        n_full × n_reduced transformation; columns ordered [boundary DOFs..., fixed-interface modes...].
    boundary : numpy.ndarray
        Indices (into the full matrices passed in) of the boundary DOFs, in the order of T's first columns.
    mode_frequencies_hz : numpy.ndarray
        Fixed-interface natural frequencies of the kept modes (Hz).
    """

    T: np.ndarray
    boundary: np.ndarray
    mode_frequencies_hz: np.ndarray

    @property
    def n_reduced(self) -> int:
        return self.T.shape[1]

    def project(self, A: np.ndarray) -> np.ndarray:
        """Tᵀ A T for a matrix, or Tᵀ f for a vector."""
        return self.T.T @ A @ self.T if A.ndim == 2 else self.T.T @ A

    def expand(self, eta: np.ndarray) -> np.ndarray:
        """Physical coordinates q = T η (η may be a matrix of column states)."""
        return self.T @ eta


def craig_bampton(M: np.ndarray, K: np.ndarray, boundary: np.ndarray, cutoff_hz: float) -> CraigBampton:
    """Craig–Bampton transformation for symmetric M (positive definite) and K.

    Parameters
    ----------
    M, K : numpy.ndarray
        Full mass and stiffness (only these define the basis; damping and gyroscopics are projected by
        the caller).
    boundary : array of int
        Indices kept as physical DOFs. With the interior fixed they must make K_ii non-singular.
    cutoff_hz : float
        Keep fixed-interface modes with natural frequency below this (Hz).
    """
    n = M.shape[0]
    boundary = np.asarray(boundary, dtype=int)
    interior = np.setdiff1d(np.arange(n), boundary)
    Kii = K[np.ix_(interior, interior)]
    Kib = K[np.ix_(interior, boundary)]
    Mii = M[np.ix_(interior, interior)]
    psi = -np.linalg.solve(Kii, Kib)
    w2, phi = sla.eigh(Kii, Mii)
    keep = w2 < (2 * np.pi * cutoff_hz) ** 2
    phi = phi[:, keep]  # mass-normalised by eigh
    nb, nm = len(boundary), int(keep.sum())
    T = np.zeros((n, nb + nm))
    T[boundary, np.arange(nb)] = 1.0
    T[np.ix_(interior, np.arange(nb))] = psi
    T[np.ix_(interior, np.arange(nb, nb + nm))] = phi
    f_hz = np.sqrt(np.maximum(w2[keep], 0.0)) / (2 * np.pi)
    return CraigBampton(readonly(T), boundary.copy(), readonly(f_hz))
