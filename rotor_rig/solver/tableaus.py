"""Rosenbrock method coefficients in the Hairer–Wanner / KPP form.

Stage i:  Y_i = y0 + Σ_j a_ij K_j,   (1/(hγ) I − J) K_i = f(t0 + α_i h, Y_i) + Σ_j (c_ij/h) K_j + γ_i h ∂f/∂t,
y1 = y0 + Σ m_j K_j,  err = Σ e_j K_j.

RODAS3 (4 stages, order 3(2)) and RODAS4 (6 stages, order 4(3)) are stiffly accurate and L-stable:
Hairer & Wanner, *Solving ODEs II* (1996) §IV.7; Sandu et al., Atmos. Environ. 31 (1997) 3459.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RosenbrockTableau:
    """Coefficients of one Rosenbrock method (arrays indexed [stage] or [stage, stage])."""

    name: str
    gamma: float
    a: np.ndarray
    c: np.ndarray
    m: np.ndarray
    e: np.ndarray
    alpha: np.ndarray
    gamma_i: np.ndarray
    new_f: np.ndarray
    error_order: float

    @property
    def stages(self) -> int:
        return len(self.m)


def _lower(values: list[float], s: int) -> np.ndarray:
    """Strictly lower-triangular s×s matrix from row-wise packed values."""
    out = np.zeros((s, s))
    k = 0
    for i in range(1, s):
        for j in range(i):
            out[i, j] = values[k]
            k += 1
    return out


RODAS3 = RosenbrockTableau(
    name="rodas3",
    gamma=0.5,
    a=_lower([0.0, 2.0, 0.0, 2.0, 0.0, 1.0], 4),
    c=_lower([4.0, 1.0, -1.0, 1.0, -1.0, -8.0 / 3.0], 4),
    m=np.array([2.0, 0.0, 1.0, 1.0]),
    e=np.array([0.0, 0.0, 0.0, 1.0]),
    alpha=np.array([0.0, 0.0, 1.0, 1.0]),
    gamma_i=np.array([0.5, 1.5, 0.0, 0.0]),
    new_f=np.array([True, False, True, True]),
    error_order=3.0,
)

_A4 = [1.544, 0.9466785280815826, 0.2557011698983284, 3.314825187068521, 2.896124015972201,
       0.9986419139977817, 1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950]
RODAS4 = RosenbrockTableau(
    name="rodas4",
    gamma=0.25,
    a=_lower(_A4 + _A4[6:10] + [1.0], 6),
    c=_lower([-5.6688, -2.430093356833875, -0.2063599157091915, -0.1073529058151375, -9.594562251023355,
              -20.47028614809616, 7.496443313967647, -10.24680431464352, -33.99990352819905,
              11.70890893206160, 8.083246795921522, -7.981132988064893, -31.52159432874371,
              16.31930543123136, -6.058818238834054], 6),
    m=np.array(_A4[6:10] + [1.0, 1.0]),
    e=np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
    alpha=np.array([0.0, 0.386, 0.21, 0.63, 1.0, 1.0]),
    gamma_i=np.array([0.25, -0.1043, 0.1035, -0.0362, 0.0, 0.0]),
    new_f=np.ones(6, dtype=bool),
    error_order=4.0,
)

TABLEAUS = {t.name: t for t in (RODAS3, RODAS4)}
