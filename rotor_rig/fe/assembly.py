"""Global assembly of the shaft, disks and damping into the full 75-DOF model (MODEL.md §5–§7).

Scatter-adds element matrices by global DOF index in a fixed order (elements 1..N, then disks) and never
mutates its inputs.
"""

from __future__ import annotations

import numpy as np

from .disk import disk_matrices
from .shaft import shaft_element_matrices

DOF_PER_NODE = 5
X, Y, THX, THY, THZ = range(5)


def dof(node: int, k: int) -> int:
    """Global 0-based index of DOF ``k`` (0..4 = x, y, θx, θy, θz) at 1-based ``node``."""
    return DOF_PER_NODE * (node - 1) + k


def assemble_shaft(
    n_elements: int,
    element_length: float,
    youngs_modulus: float,
    shear_modulus: float,
    density: float,
    diameter: float,
    kappa: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Assemble M, K, G of a uniform shaft of ``n_elements`` equal Timoshenko elements.

    Returns
    -------
    M, K, G : numpy.ndarray
        Square matrices of size 5 (n_elements + 1).
    """
    n = DOF_PER_NODE * (n_elements + 1)
    M = np.zeros((n, n))
    K = np.zeros((n, n))
    G = np.zeros((n, n))
    Me, Ke, Ge = shaft_element_matrices(youngs_modulus, shear_modulus, density, diameter, element_length,
                                        kappa)
    for e in range(n_elements):
        idx = np.arange(DOF_PER_NODE * e, DOF_PER_NODE * e + 10)
        block = np.ix_(idx, idx)
        M[block] += Me
        K[block] += Ke
        G[block] += Ge
    return M, K, G


def add_disk(M: np.ndarray, G: np.ndarray, node: int, mass: float, polar_inertia: float,
             diametral_inertia: float) -> tuple[np.ndarray, np.ndarray]:
    """Return copies of M and G with a rigid disk added at 1-based ``node``."""
    Md, Gd = disk_matrices(mass, polar_inertia, diametral_inertia)
    idx = np.arange(dof(node, 0), dof(node, 0) + DOF_PER_NODE)
    M = M.copy()
    G = G.copy()
    M[np.ix_(idx, idx)] += Md
    G[np.ix_(idx, idx)] += Gd
    return M, G


def rayleigh_damping(M: np.ndarray, K: np.ndarray, a: float, b: float) -> np.ndarray:
    """C = a M + b K (MODEL.md §7)."""
    return a * M + b * K


def gravity_load(M: np.ndarray, g: float) -> np.ndarray:
    """Consistent gravity load −g M r_y, r_y = rigid unit translation along y (MODEL.md §6.2)."""
    r_y = np.zeros(M.shape[0])
    r_y[Y::DOF_PER_NODE] = 1.0
    return -g * (M @ r_y)


def lateral_dofs(n_nodes: int) -> np.ndarray:
    """Indices of the 4 n_nodes lateral DOFs (x, y, θx, θy at every node)."""
    return np.array([dof(n, k) for n in range(1, n_nodes + 1) for k in (X, Y, THX, THY)])


def torsional_dofs(n_nodes: int) -> np.ndarray:
    """Indices of the θz DOFs."""
    return np.array([dof(n, THZ) for n in range(1, n_nodes + 1)])
