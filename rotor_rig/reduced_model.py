"""`ReducedModel`: the Craig–Bampton model the time integrator runs on (MODEL.md §11.2).

Lateral part: boundary DOFs x, y at the two bearings and the rub node (physical, so the nonlinear forces
act on them directly) plus fixed-interface modes below ``reduction.cutoff_hz``. Torsional part: the lowest
``torsion.modes`` modes of the torsion model with θz1 prescribed (ideal drive) or a coupling spring, driven
one-way by the rub friction torque (MODEL.md §6.4). Gravity and unbalance are applied as Tᵀ F.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .arrays import readonly
from .fe.assembly import THZ, X, Y, dof
from .model import RotorModel
from .reduction import craig_bampton


@dataclass(frozen=True)
class ReducedModel:
    """Reduced matrices and attachment data (read-only).

    Attributes
    ----------
    model : RotorModel
        The full model it was reduced from.
    T : numpy.ndarray
        n_dof × n map from reduced coordinates η to the full DOFs, q = T η.
    M, K, C, G : numpy.ndarray
        Reduced matrices (n × n).
    f_gravity : numpy.ndarray
        Tᵀ F_g.
    bidx : numpy.ndarray
        Reduced indices of [x, y] of bearing 1, bearing 2 and the rub node (6 ints).
    n_lateral : int
        Number of lateral reduced coordinates (the first ``n_lateral`` of η).
    """

    model: RotorModel
    T: np.ndarray
    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    G: np.ndarray
    f_gravity: np.ndarray
    bidx: np.ndarray
    n_lateral: int
    lateral_mode_hz: np.ndarray
    torsion_mode_hz: np.ndarray

    @property
    def n(self) -> int:
        return self.M.shape[0]

    def physical(self, node: int, k: int) -> np.ndarray:
        """Row of T giving full DOF ``k`` (0..4) of 1-based ``node`` from η."""
        return self.T[dof(node, k)]


def reduce_model(model: RotorModel, cutoff_hz: float | None = None, torsion_modes: int | None = None
                 ) -> ReducedModel:
    """Craig–Bampton reduction of ``model`` (lateral) plus modal truncation of torsion.

    Parameters
    ----------
    model : RotorModel
    cutoff_hz : float, optional
        Fixed-interface mode cut-off (Hz); default ``reduction.cutoff_hz`` of the model's config.
        ``numpy.inf`` keeps every interior mode, which reproduces the full lateral model exactly.
    torsion_modes : int, optional
        Torsional modes kept; default ``torsion.modes``.
    """
    cfg = model.config
    cutoff_hz = cfg.reduction.cutoff_hz if cutoff_hz is None else cutoff_hz
    torsion_modes = cfg.torsion.modes if torsion_modes is None else torsion_modes
    lat = model.lateral
    b_nodes = list(model.bearing_nodes)
    rub_node = model.rub_node
    nodes = b_nodes + ([rub_node] if rub_node not in b_nodes else [])
    boundary_full = [dof(n, k) for n in nodes for k in (X, Y)]
    pos_in_lat = {g: i for i, g in enumerate(lat)}
    boundary_lat = np.array([pos_in_lat[g] for g in boundary_full])
    Ml = model.M[np.ix_(lat, lat)]
    Kl = model.K[np.ix_(lat, lat)]
    cb = craig_bampton(Ml, Kl, boundary_lat, cutoff_hz)
    n_lat = cb.n_reduced

    tors = model.torsional
    Mt, Kt, _ = model.torsion_matrices()
    if torsion_modes > 0:
        w2, phi_t = sla.eigh(Kt, Mt)
        phi_t = phi_t[:, :torsion_modes]
        tors_hz = np.sqrt(np.maximum(w2[:torsion_modes], 0.0)) / (2 * np.pi)
    else:
        phi_t = np.zeros((len(tors), 0))
        tors_hz = np.zeros(0)

    n = n_lat + phi_t.shape[1]
    T = np.zeros((model.n_dof, n))
    T[np.ix_(lat, np.arange(n_lat))] = cb.T
    T[np.ix_(tors, np.arange(n_lat, n))] = phi_t
    rub_pos = nodes.index(rub_node)
    bidx = np.array([0, 1, 2, 3, 2 * rub_pos, 2 * rub_pos + 1], dtype=np.int64)
    Kr = T.T @ model.K @ T
    if cfg.torsion.drive == "coupling":
        # The drive coupling is a spring to ground on θz1; it is not part of the shaft's K.
        t1 = T[dof(1, THZ)]
        Kr += cfg.torsion.coupling_stiffness * np.outer(t1, t1)
    return ReducedModel(
        model=model,
        T=readonly(T),
        M=readonly(T.T @ model.M @ T),
        K=readonly(Kr),
        C=readonly(T.T @ model.C @ T),
        G=readonly(T.T @ model.G @ T),
        f_gravity=readonly(T.T @ model.f_gravity),
        bidx=readonly(bidx),
        n_lateral=n_lat,
        lateral_mode_hz=cb.mode_frequencies_hz,
        torsion_mode_hz=readonly(tors_hz),
    )


def rub_torque_input(reduced: ReducedModel) -> np.ndarray:
    """Tᵀ e_θz(rub node): how the rub friction torque enters the reduced equations."""
    return reduced.T[dof(reduced.model.rub_node, THZ)].copy()
