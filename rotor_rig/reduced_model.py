"""`ReducedModel`: the Craig–Bampton model the time integrator runs on (MODEL.md §11.2).

Lateral part: boundary DOFs x, y at the two bearings and the rub node (physical, so the nonlinear forces
act on them directly), with a crack (MODEL.md §16.6) the four lateral DOFs of both nodes of the cracked
element, plus fixed-interface modes below ``reduction.cutoff_hz``; with a flexible stator (§16.2) its two
coordinates (x_s, y_s) last. Torsional part: the lowest ``torsion.modes`` modes of the torsion model with
θz1 prescribed (ideal drive) or a coupling spring, driven one-way by the rub friction torque (MODEL.md
§6.4). Gravity and unbalance are applied as Tᵀ F.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .arrays import readonly
from .fe.assembly import THX, THY, THZ, X, Y, dof
from .fe.shaft import IX
from .linear import solve_with_prescribed
from .model import RotorModel, shaft_element_stiffness
from .reduction import craig_bampton

# The crack's 8 lateral element DOFs, in this order: node e then node e + 1, each (x, y, θx, θy).
CRACK_DOFS = (X, Y, THX, THY)
# Of those 8, the (x, θy) of both nodes: the x–z bending plane, where Kb sits in K0 + Kc.
CRACK_BENDING = (0, 3, 4, 7)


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
        Reduced indices of [x, y] of bearing 1, bearing 2, the rub node and a flexible stator (8 ints; the
        stator's are -1 for a rigid one).
    n_lateral : int
        Number of lateral reduced coordinates (the first ``n_lateral`` of η, the stator's included).
    crack_index : numpy.ndarray
        Reduced indices of the cracked element's 8 lateral DOFs (`CRACK_DOFS` at node e, then e + 1), all
        physical boundary coordinates; empty without a crack.
    crack_stiffness : numpy.ndarray
        (3, 8, 8) [K0, Kc, Ks]: the element's bending stiffness in the plane of a crack normal at angle θ
        from +x is K0 + cos 2θ Kc + sin 2θ Ks (MODEL.md §16.6); zeros without a crack.
    crack_open_angle_rad : float
        Direction (from +x towards +y) of the tension side of the cracked element's static bending under
        gravity: a crack whose normal points there is fully open (−π/2 where the element sags, +π/2 where
        it hogs, as next to an overhung disk); −π/2 without a crack or gravity.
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
    crack_index: np.ndarray
    crack_stiffness: np.ndarray
    crack_open_angle_rad: float = -0.5 * np.pi

    @property
    def n(self) -> int:
        return self.M.shape[0]

    @property
    def has_flexible_stator(self) -> bool:
        """Whether the stator ring has its own coordinates (``stator.stiffness`` > 0)."""
        return bool(self.bidx[6] >= 0)

    @property
    def has_crack(self) -> bool:
        return len(self.crack_index) > 0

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
    crack_full = [dof(n, k) for n in crack_nodes(cfg) for k in CRACK_DOFS]
    boundary_full += [g for g in crack_full if g not in boundary_full]
    pos_in_lat = {g: i for i, g in enumerate(lat)}
    boundary_lat = np.array([pos_in_lat[g] for g in boundary_full])
    Ml = model.M[np.ix_(lat, lat)]
    Kl = model.K[np.ix_(lat, lat)]
    cb = craig_bampton(Ml, Kl, boundary_lat, cutoff_hz)
    n_cb = cb.n_reduced
    st = cfg.stator
    flexible = st.stiffness > 0.0
    n_lat = n_cb + (2 if flexible else 0)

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
    # The stator's coordinates are no DOF of the shaft: zero columns of T, their own M, K, C block.
    T = np.zeros((model.n_dof, n))
    T[np.ix_(lat, np.arange(n_cb))] = cb.T
    T[np.ix_(tors, np.arange(n_lat, n))] = phi_t
    rub_pos = nodes.index(rub_node)
    stator = (n_cb, n_cb + 1) if flexible else (-1, -1)
    bidx = np.array([0, 1, 2, 3, 2 * rub_pos, 2 * rub_pos + 1, *stator], dtype=np.int64)
    Mr, Kr, Cr = T.T @ model.M @ T, T.T @ model.K @ T, T.T @ model.C @ T
    if flexible:
        for i in stator:
            Mr[i, i], Kr[i, i], Cr[i, i] = st.mass, st.stiffness, st.damping
    if cfg.torsion.drive == "coupling":
        # The drive coupling is a spring to ground on θz1; it is not part of the shaft's K.
        t1 = T[dof(1, THZ)]
        Kr += cfg.torsion.coupling_stiffness * np.outer(t1, t1)
    crack_index = np.array([boundary_full.index(g) for g in crack_full], dtype=np.int64)
    return ReducedModel(
        model=model,
        T=readonly(T),
        M=readonly(Mr),
        K=readonly(Kr),
        C=readonly(Cr),
        G=readonly(T.T @ model.G @ T),
        f_gravity=readonly(T.T @ model.f_gravity),
        bidx=readonly(bidx),
        n_lateral=n_lat,
        lateral_mode_hz=cb.mode_frequencies_hz,
        torsion_mode_hz=readonly(tors_hz),
        crack_index=readonly(crack_index),
        crack_stiffness=readonly(crack_plane_stiffness(model) if len(crack_full) else np.zeros((3, 8, 8))),
        crack_open_angle_rad=crack_open_angle(model) if len(crack_full) else -0.5 * np.pi,
    )


def crack_nodes(cfg) -> tuple[int, ...]:
    """The two nodes of the cracked element (none without a crack)."""
    e = cfg.crack.element
    return (e, e + 1) if e > 0 else ()


def crack_plane_stiffness(model: RotorModel) -> np.ndarray:
    """[K0, Kc, Ks] of the cracked element (MODEL.md §16.6), in the order of `CRACK_DOFS` at both nodes.

    Bending in the plane of the crack normal n = (cos θ, sin θ) has the displacement u = cos θ x + sin θ y
    and, as the x–z plane pairs x with +θy and the y–z plane y with −θx (fe/shaft.py), the slope
    u' = cos θ θy − sin θ θx; its stiffness is Lᵀ Kb L with L(θ) = cos θ Lc + sin θ Ls mapping the 8 DOFs
    to (u1, u1', u2, u2') and Kb the element's x–z bending block. Expanding the square in cos 2θ, sin 2θ
    gives the three matrices.
    """
    Kb = shaft_element_stiffness(model.config)[np.ix_(IX, IX)]
    Lc = np.zeros((4, 8))
    Ls = np.zeros((4, 8))
    for node in range(2):
        o = 4 * node
        Lc[2 * node, o + 0] = 1.0      # u  = cos θ x  + sin θ y
        Ls[2 * node, o + 1] = 1.0
        Lc[2 * node + 1, o + 3] = 1.0  # u' = cos θ θy − sin θ θx
        Ls[2 * node + 1, o + 2] = -1.0
    A = Lc.T @ Kb @ Lc
    B = Ls.T @ Kb @ Ls
    C = Lc.T @ Kb @ Ls + Ls.T @ Kb @ Lc
    return np.stack([(A + B) / 2, (A - B) / 2, C / 2])


def crack_bending_block(crack_stiffness: np.ndarray) -> np.ndarray:
    """Kb (4 × 4) of [K0, Kc, Ks] (`crack_plane_stiffness`), for the kernel's factored product Lᵀ Kb L q.

    K0 + Kc = Lcᵀ Kb Lc, and Lc picks (x, θy) at both nodes: its rows and columns 0, 3, 4, 7 are Kb. Zeros
    without a crack. A writable C-ordered copy (numba compiles a read-only array as another type).
    """
    k = np.asarray(crack_stiffness, dtype=float)
    return np.ascontiguousarray((k[0] + k[1])[np.ix_(CRACK_BENDING, CRACK_BENDING)])


def crack_open_angle(model: RotorModel) -> float:
    """Direction of the tension side of the cracked element's static bending under gravity (rad).

    The shaft pinned at its bearing nodes carries its weight (the journals' own positions only add a rigid
    motion, no bending). The element's curvature vector is κ = (x'', y'') with x' = θy and y' = −θx
    (fe/shaft.py), here the change of slope over the element; the fibres on the side −κ are stretched, so a
    crack opens when its normal points there (Mayes & Davies 1984; MODEL.md §16.6). Without gravity there is
    no static bending: the gravity direction −π/2 is returned.
    """
    e = model.config.crack.element
    lat = model.lateral
    pos = {g: i for i, g in enumerate(lat)}
    pinned = {pos[dof(nd, k)]: 0.0 for nd in model.bearing_nodes for k in (X, Y)}
    u = np.zeros(model.n_dof)
    u[lat] = solve_with_prescribed(model.K[np.ix_(lat, lat)], model.f_gravity[lat], pinned)
    length = model.config.shaft.element_length
    kx = (u[dof(e + 1, THY)] - u[dof(e, THY)]) / length
    ky = -(u[dof(e + 1, THX)] - u[dof(e, THX)]) / length
    if math.hypot(kx, ky) == 0.0:
        return -0.5 * math.pi
    return math.atan2(-ky, -kx)


def rub_torque_input(reduced: ReducedModel) -> np.ndarray:
    """Tᵀ e_θz(rub node): how the rub friction torque enters the reduced equations."""
    return reduced.T[dof(reduced.model.rub_node, THZ)].copy()
