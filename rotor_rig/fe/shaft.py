"""Timoshenko shaft element with rotary inertia, gyroscopics and torsion.

Nelson (1980) / Friswell, Penny, Garvey & Lees (2010), *Dynamics of Rotating Machines*, ch. 5, in the
closed forms of MODEL.md §3. Element DOFs, 0-based::

    q_e = [x1, y1, θx1, θy1, θz1, x2, y2, θx2, θy2, θz2]

The x–z bending plane uses (x, θy), a standard (w, +w') pair; the y–z plane uses (y, −θx), so every
y-plane matrix is the x-plane matrix conjugated by T4 = diag(1, −1, 1, −1) (MODEL.md §2, §3.5).
"""

from __future__ import annotations

import numpy as np

# Index maps inside the 10-DOF element (MODEL.md §3.5).
IX = np.array([0, 3, 5, 8])  # x1, θy1, x2, θy2
IY = np.array([1, 2, 6, 7])  # y1, θx1, y2, θx2
IZ = np.array([4, 9])  # θz1, θz2
T4 = np.diag([1.0, -1.0, 1.0, -1.0])


def shear_coefficient(poisson: float, formula: str = "cowper") -> float:
    """Shear coefficient κ of a solid circular section.

    Parameters
    ----------
    poisson : float
        Poisson ratio ν.
    formula : {"cowper", "hutchinson", "paper"}
        ``cowper``: 6(1+ν)/(7+6ν) (Cowper 1966, the default, MODEL.md §3.2); ``hutchinson``:
        6(1+ν)²/(7+12ν+4ν²) (Hutchinson 2001); ``paper``: 6(1+ν)/(7+12ν+4ν²), the garbled eq. (6).
    """
    nu = poisson
    if formula == "cowper":
        return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)
    if formula == "hutchinson":
        return 6.0 * (1.0 + nu) ** 2 / (7.0 + 12.0 * nu + 4.0 * nu**2)
    if formula == "paper":
        return 6.0 * (1.0 + nu) / (7.0 + 12.0 * nu + 4.0 * nu**2)
    raise ValueError(f"shear formula {formula!r}: expected cowper, hutchinson or paper")


def shear_parameter(youngs_modulus: float, shear_modulus: float, kappa: float, diameter: float,
                    length: float) -> float:
    """Φ = 12 E I / (κ G A Le²) of a solid circular element (dimensionless)."""
    area = np.pi * diameter**2 / 4.0
    inertia = np.pi * diameter**4 / 64.0
    return 12.0 * youngs_modulus * inertia / (kappa * shear_modulus * area * length**2)


def _plane_matrices(E: float, rho: float, d: float, Le: float, phi: float):
    """The 4×4 plane matrices Kb, MT, MR of MODEL.md §3.4 for DOFs (w1, φ1, w2, φ2)."""
    A = np.pi * d**2 / 4.0
    I = np.pi * d**4 / 64.0  # noqa: E741 - the textbook symbol
    D = 1.0 + phi
    L = Le
    # fmt: off
    Kb = E * I / (L**3 * D) * np.array([
        [ 12.0,      6*L,            -12.0,     6*L          ],
        [ 6*L,      (4+phi)*L**2,    -6*L,     (2-phi)*L**2  ],
        [-12.0,     -6*L,             12.0,    -6*L          ],
        [ 6*L,      (2-phi)*L**2,    -6*L,     (4+phi)*L**2  ],
    ])
    m1 = 312 + 588*phi + 280*phi**2
    m2 = (44 + 77*phi + 35*phi**2) * L
    m3 = 108 + 252*phi + 140*phi**2
    m4 = -(26 + 63*phi + 35*phi**2) * L
    m5 = (8 + 14*phi + 7*phi**2) * L**2
    m6 = -(6 + 14*phi + 7*phi**2) * L**2
    MT = rho * A * L / (840 * D**2) * np.array([
        [ m1,  m2,  m3,  m4],
        [ m2,  m5, -m4,  m6],
        [ m3, -m4,  m1, -m2],
        [ m4,  m6, -m2,  m5],
    ])
    r2 = (3 - 15*phi) * L
    r3 = (4 + 5*phi + 10*phi**2) * L**2
    r4 = (-1 - 5*phi + 5*phi**2) * L**2
    MR = rho * I / (30 * L * D**2) * np.array([
        [ 36.0,  r2,  -36.0,  r2],
        [ r2,    r3,  -r2,    r4],
        [-36.0, -r2,   36.0, -r2],
        [ r2,    r4,  -r2,    r3],
    ])
    # fmt: on
    return Kb, MT, MR


def shaft_element_matrices(
    youngs_modulus: float,
    shear_modulus: float,
    density: float,
    diameter: float,
    length: float,
    kappa: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, stiffness and gyroscopic matrices of one Timoshenko shaft element.

    Parameters
    ----------
    youngs_modulus : float
        E (Pa).
    shear_modulus : float
        G (Pa).
    density : float
        ρ (kg/m³).
    diameter : float
        Solid section diameter d (m).
    length : float
        Element length Le (m).
    kappa : float
        Shear coefficient κ; ``numpy.inf`` gives the Euler–Bernoulli element (Φ = 0, rotary inertia kept).

    Returns
    -------
    M, K, G : numpy.ndarray
        10×10 matrices in the element DOF order. G enters the equations as +Ω G q̇ and is skew.
    """
    phi = 0.0 if np.isinf(kappa) else shear_parameter(youngs_modulus, shear_modulus, kappa, diameter, length)
    Kb, MT, MR = _plane_matrices(youngs_modulus, density, diameter, length, phi)
    J = np.pi * diameter**4 / 32.0
    M = np.zeros((10, 10))
    K = np.zeros((10, 10))
    G = np.zeros((10, 10))
    ix, iy, iz = np.ix_(IX, IX), np.ix_(IY, IY), np.ix_(IZ, IZ)
    K[ix] = Kb
    K[iy] = T4 @ Kb @ T4
    K[iz] = shear_modulus * J / length * np.array([[1.0, -1.0], [-1.0, 1.0]])
    M[ix] = MT + MR
    M[iy] = T4 @ (MT + MR) @ T4
    M[iz] = density * J * length / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    # Kinetic energy term ρJΩ θ̇x θy with J = 2I gives G = 2 MR arranged antisymmetrically (MODEL.md §3.5).
    G[np.ix_(IX, IY)] = 2.0 * MR @ T4
    G[np.ix_(IY, IX)] = -2.0 * T4 @ MR
    return M, K, G
