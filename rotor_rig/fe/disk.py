"""Rigid disk lumped at a node (MODEL.md §4; Friswell et al. 2010 §5.2).

Node DOFs [x, y, θx, θy, θz]. The gyroscopic coupling follows from T_rot ≈ ½Jd(θ̇x²+θ̇y²) + ½Jp(Ω+θ̇z)²
+ Jp Ω θ̇x θy; the Ω̇-stiffness term of a speed ramp is omitted (MODEL.md §4 DECISION).
"""

from __future__ import annotations

import numpy as np


def disk_matrices(mass: float, polar_inertia: float,
                  diametral_inertia: float) -> tuple[np.ndarray, np.ndarray]:
    """Mass and gyroscopic matrices of a rigid disk.

    Parameters
    ----------
    mass : float
        Disk mass m (kg).
    polar_inertia, diametral_inertia : float
        Jp and Jd (kg m²).

    Returns
    -------
    M, G : numpy.ndarray
        5×5 matrices in the node DOF order; G enters as +Ω G q̇.
    """
    M = np.diag([mass, mass, diametral_inertia, diametral_inertia, polar_inertia])
    G = np.zeros((5, 5))
    G[2, 3] = polar_inertia
    G[3, 2] = -polar_inertia
    return M, G
