"""numba kernel: right-hand side and adaptive Rosenbrock stepper on the reduced rotor model.

Everything here is plain arrays and scalars so that numba compiles it once (``cache=True``) and the loop
allocates nothing per step. `rotor_rig.solver.simulator.Simulator` packs the model into these arrays and
keeps the integrator state between chunks.

Lateral state z = [q, v] (2n, n lateral reduced coordinates). Acceleration (MODEL.md §10, premultiplied
by M⁻¹):

    a = −AK q − (AC + Ω AG) v + f0 + Ω² (cos φ Pc + sin φ Ps) + Ω̇ (sin φ Pc − cos φ Ps)
        + BB · F_b(q_b, v_b, Ω)

F_b stacks the journal forces of the two bearings (film plus preload), the rub force on the rotor and, for a
flexible stator, the rub reaction plus the support's pull towards its rest position on the stator's own
coordinates (8 components) acting on the coordinates ``bidx``; the rub law sees the rotor's position relative
to the stator (offset, or moving). A crack adds β f(φ) K_ξ(φ + γ) q_c on the cracked element's boundary
coordinates ``cidx`` (MODEL.md §16.6), through ``CB``; ``KB`` is the element's bending block (`crack_force`).
The torsional modes are driven one-way by the rub friction torque M_z (MODEL.md §6.4) and never feed back, so
they are not part of the stiff Rosenbrock system: each mode is advanced exactly over every accepted step with
M_z interpolated linearly between the step ends (`torsion_step`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..forces.capone import bushing_contact_force, capone_force
from ..forces.linear_bearing import linear_bearing_force
from ..forces.rub import rub_force

# Layout of the float parameter vector `fp`.
FP_BEARING_MODEL = 0  # 0 = capone, 1 = linear
FP_MU, FP_R, FP_L, FP_C, FP_EPSMAX = 1, 2, 3, 4, 5
FP_KLIN, FP_CLIN = 6, 7
FP_BUSHING, FP_BUSH_ONSET, FP_BUSH_K, FP_BUSH_C = 8, 9, 10, 11
FP_RUB_ON, FP_RUB_DELTA, FP_RUB_K, FP_RUB_F, FP_RUB_ALPHA, FP_RUB_R2, FP_RUB_VEPS = 12, 13, 14, 15, 16, 17, 18
FP_RAMP_TERM = 19
FP_RTOL = 20
FP_STEPS_PER_REV = 21
FP_DIVERGENCE_EPS = 22
FP_H_MIN = 23
FP_STATOR_X0, FP_STATOR_Y0, FP_STATOR_FLEX, FP_STATOR_K = 24, 25, 26, 27  # MODEL.md §16.1, §16.2
FP_PRELOAD = 28  # 28..31: (Fx, Fy) on journal 1, then journal 2 (N), MODEL.md §16.5
FP_CRACK_ON, FP_CRACK_LOSS, FP_CRACK_GAMMA, FP_CRACK_OPEN = 32, 33, 34, 35  # MODEL.md §16.6
# cos, sin of γ and of γ − θ_open (`set_crack_angles`): the crack's phase from the shaft's cos φ, sin φ.
FP_CRACK_COS_G, FP_CRACK_SIN_G, FP_CRACK_COS_GO, FP_CRACK_SIN_GO = 36, 37, 38, 39
FP_SIZE = 40
N_FORCES = 8  # components of F_b

# Layout of the float solver-state vector `ts`.
TS_T, TS_TPREV, TS_H, TS_ERR_OLD = 0, 1, 2, 3
TS_SIZE = 4

# Layout of the integer solver-state vector `ist`.
IS_NEXT_SAMPLE, IS_STEPS, IS_REJECTED, IS_NEXT_REV, IS_STATUS, IS_FEVALS = 0, 1, 2, 3, 4, 5
IS_SIZE = 6

# Fast-math without the no-NaN/no-inf assumptions, so the divergence checks keep working.
FASTMATH = {"nsz", "arcp", "contract", "reassoc"}

STATUS_OK = 0
STATUS_NONFINITE = 1
STATUS_ECCENTRICITY = 2
STATUS_STEP_TOO_SMALL = 3


@njit(cache=True)
def speed_at(t, kt, kw, kphi):
    """Ω (rad/s), Ω̇ (rad/s²) and φ (rad) of a piecewise-linear speed profile at time t."""
    n = kt.shape[0]
    if t <= kt[0]:
        return kw[0], 0.0, kphi[0] + kw[0] * (t - kt[0])
    if t >= kt[n - 1]:
        return kw[n - 1], 0.0, kphi[n - 1] + kw[n - 1] * (t - kt[n - 1])
    i = np.searchsorted(kt, t, side="right") - 1
    dt = kt[i + 1] - kt[i]
    acc = (kw[i + 1] - kw[i]) / dt
    s = t - kt[i]
    return kw[i] + acc * s, acc, kphi[i] + kw[i] * s + 0.5 * acc * s * s


@njit(cache=True)
def next_knot_after(t, kt):
    """The first knot time strictly after t (inf if none)."""
    i = np.searchsorted(kt, t, side="right")
    if i >= kt.shape[0]:
        return np.inf
    return kt[i]


@njit(cache=True, fastmath=FASTMATH)
def bearing_force(x, y, vx, vy, omega, fp):
    """Force (N) of one bearing on its journal: Capone film plus bushing contact, or the linear support."""
    if fp[FP_BEARING_MODEL] == 0.0:
        fx, fy = capone_force(x, y, vx, vy, omega, fp[FP_MU], fp[FP_R], fp[FP_L], fp[FP_C], fp[FP_EPSMAX])
        if fp[FP_BUSHING] != 0.0:
            bx, by = bushing_contact_force(x, y, vx, vy, fp[FP_C], fp[FP_BUSH_ONSET], fp[FP_BUSH_K],
                                           fp[FP_BUSH_C])
            fx += bx
            fy += by
        return fx, fy
    return linear_bearing_force(x, y, vx, vy, fp[FP_KLIN], fp[FP_CLIN])


@njit(cache=True, fastmath=FASTMATH)
def stator_force(x, y, vx, vy, omega, fp):
    """Rub force (N) and friction torque (N m) at the rub node; zero when rub is disabled."""
    if fp[FP_RUB_ON] == 0.0:
        return 0.0, 0.0, 0.0
    fx, fy, mz, _pn, _pen = rub_force(x, y, vx, vy, omega, fp[FP_RUB_DELTA], fp[FP_RUB_K], fp[FP_RUB_F],
                                      fp[FP_RUB_ALPHA], fp[FP_RUB_R2], fp[FP_RUB_VEPS])
    return fx, fy, mz


@njit(cache=True, fastmath=FASTMATH)
def node_force(k, x, y, vx, vy, omega, fp):
    """Force law of boundary node k (0, 1: bearing film; 2: rub, at the position relative to the stator)
    and the torque (rub only). Constant terms (preload, the stator support's pull) are not included."""
    if k < 2:
        fx, fy = bearing_force(x, y, vx, vy, omega, fp)
        return fx, fy, 0.0
    return stator_force(x, y, vx, vy, omega, fp)


@njit(cache=True)
def stator_state(qb, vb, fp):
    """Stator centre (x, y) and velocity: its coordinates if flexible, else the fixed offset."""
    if fp[FP_STATOR_FLEX] != 0.0:
        return qb[6], qb[7], vb[6], vb[7]
    return fp[FP_STATOR_X0], fp[FP_STATOR_Y0], 0.0, 0.0


@njit(cache=True)
def gather(z, n, bidx, qb, vb):
    """Positions and velocities of the force coordinates ``bidx`` (0 where an index is -1)."""
    for j in range(N_FORCES):
        b = bidx[j]
        if b >= 0:
            qb[j] = z[b]
            vb[j] = z[n + b]
        else:
            qb[j] = 0.0
            vb[j] = 0.0


@njit(cache=True)
def rub_series(x, y, vx, vy, sx, sy, svx, svy, omega, fp, pn, pen, mz):
    """Rub normal force, penetration and torque for arrays of rub-node and stator states (ground truth)."""
    for i in range(x.shape[0]):
        if fp[FP_RUB_ON] == 0.0:
            pn[i] = pen[i] = mz[i] = 0.0
            continue
        _, _, m, p_n, p = rub_force(x[i] - sx[i], y[i] - sy[i], vx[i] - svx[i], vy[i] - svy[i], omega[i],
                                    fp[FP_RUB_DELTA], fp[FP_RUB_K], fp[FP_RUB_F], fp[FP_RUB_ALPHA],
                                    fp[FP_RUB_R2], fp[FP_RUB_VEPS])
        pn[i] = p_n
        pen[i] = p
        mz[i] = m


@njit(cache=True, fastmath=FASTMATH)
def boundary_forces(qb, vb, omega, fp, out):
    """Fill out[0:8] with the journal forces, the rub force and the stator's force; return the rub torque."""
    for k in range(2):
        fx, fy = bearing_force(qb[2 * k], qb[2 * k + 1], vb[2 * k], vb[2 * k + 1], omega, fp)
        out[2 * k] = fx + fp[FP_PRELOAD + 2 * k]
        out[2 * k + 1] = fy + fp[FP_PRELOAD + 2 * k + 1]
    sx, sy, svx, svy = stator_state(qb, vb, fp)
    fx, fy, mz = stator_force(qb[4] - sx, qb[5] - sy, vb[4] - svx, vb[5] - svy, omega, fp)
    out[4] = fx
    out[5] = fy
    if fp[FP_STATOR_FLEX] != 0.0:
        # m_s ẍ_s + c_s ẋ_s + k_s (x_s − x_s0) = −F_rub (MODEL.md §16.2); k_s x_s, c_s ẋ_s are in AK, AC.
        out[6] = -fx + fp[FP_STATOR_K] * fp[FP_STATOR_X0]
        out[7] = -fy + fp[FP_STATOR_K] * fp[FP_STATOR_Y0]
    else:
        out[6] = 0.0
        out[7] = 0.0
    return mz


def set_crack_angles(fp: np.ndarray, gamma_rad: float, open_rad: float) -> None:
    """Store the crack's angle γ and opening angle θ_open in ``fp``, with the cosines and sines the kernel
    uses (so that it needs no trigonometry of its own for the crack)."""
    fp[FP_CRACK_GAMMA], fp[FP_CRACK_OPEN] = gamma_rad, open_rad
    fp[FP_CRACK_COS_G], fp[FP_CRACK_SIN_G] = np.cos(gamma_rad), np.sin(gamma_rad)
    fp[FP_CRACK_COS_GO], fp[FP_CRACK_SIN_GO] = np.cos(gamma_rad - open_rad), np.sin(gamma_rad - open_rad)


@njit(cache=True, fastmath=FASTMATH)
def crack_phase(c, s, fp):
    """(cos θ, sin θ, β f, β df/dθ) of the crack at shaft phase φ (c = cos φ, s = sin φ), MODEL.md §16.6.

    The crack normal ξ sits at θ = φ + γ; breathing opens it by f = (1 + cos(θ − θ_open))/2 (Mayes & Davies),
    θ_open the tension side of the element's static bending (`ReducedModel.crack_open_angle_rad`). The
    angle sums come from the stored cos, sin of γ and γ − θ_open: no trigonometric call per evaluation.
    """
    cg, sg = fp[FP_CRACK_COS_G], fp[FP_CRACK_SIN_G]
    cgo, sgo = fp[FP_CRACK_COS_GO], fp[FP_CRACK_SIN_GO]
    half_beta = 0.5 * fp[FP_CRACK_LOSS]
    cos_psi = c * cgo - s * sgo
    sin_psi = s * cgo + c * sgo
    return c * cg - s * sg, s * cg + c * sg, half_beta * (1.0 + cos_psi), -half_beta * sin_psi


@njit(cache=True, fastmath=FASTMATH)
def crack_force(cphi, sphi, KB, fp, z, cidx, out, dout, with_derivative):
    """The crack's force β f K_ξ q_c on its 8 element coordinates (into ``out``) and, ``with_derivative``,
    its rate per radian of shaft phase (into ``dout``), at shaft phase φ (cos φ, sin φ), MODEL.md §16.6.

    K_ξ = Lᵀ Kb L (`ReducedModel.crack_stiffness`): L(θ) maps the element's (x, y, θx, θy) at both nodes to
    the bending in the plane of the crack normal, u = cos θ x + sin θ y and u' = cos θ θy − sin θ θx, and
    ``KB`` is the element's 4 × 4 bending block Kb. Applied as L, Kb, Lᵀ in turn (about 40 operations, not the
    192 of the expanded 8 × 8 matrix).
    """
    c, s, bf, dbf = crack_phase(cphi, sphi, fp)
    w0 = c * z[cidx[0]] + s * z[cidx[1]]
    w1 = c * z[cidx[3]] - s * z[cidx[2]]
    w2 = c * z[cidx[4]] + s * z[cidx[5]]
    w3 = c * z[cidx[7]] - s * z[cidx[6]]
    g = (KB[0, 0] * w0 + KB[0, 1] * w1 + KB[0, 2] * w2 + KB[0, 3] * w3,
         KB[1, 0] * w0 + KB[1, 1] * w1 + KB[1, 2] * w2 + KB[1, 3] * w3,
         KB[2, 0] * w0 + KB[2, 1] * w1 + KB[2, 2] * w2 + KB[2, 3] * w3,
         KB[3, 0] * w0 + KB[3, 1] * w1 + KB[3, 2] * w2 + KB[3, 3] * w3)
    for k in range(2):
        u, du = g[2 * k], g[2 * k + 1]
        out[4 * k] = bf * c * u
        out[4 * k + 1] = bf * s * u
        out[4 * k + 2] = -bf * s * du
        out[4 * k + 3] = bf * c * du
    if with_derivative:
        # d/dθ (f Lᵀ Kb L q) = f' Lᵀ Kb L q + f (L'ᵀ Kb L q + Lᵀ Kb L' q), L' = dL/dθ.
        p0 = -s * z[cidx[0]] + c * z[cidx[1]]
        p1 = -s * z[cidx[3]] - c * z[cidx[2]]
        p2 = -s * z[cidx[4]] + c * z[cidx[5]]
        p3 = -s * z[cidx[7]] - c * z[cidx[6]]
        for k in range(2):
            u, du = g[2 * k], g[2 * k + 1]
            a, b = 2 * k, 2 * k + 1
            gp = KB[a, 0] * p0 + KB[a, 1] * p1 + KB[a, 2] * p2 + KB[a, 3] * p3
            dgp = KB[b, 0] * p0 + KB[b, 1] * p1 + KB[b, 2] * p2 + KB[b, 3] * p3
            dout[4 * k] = dbf * c * u + bf * (-s * u + c * gp)
            dout[4 * k + 1] = dbf * s * u + bf * (c * u + s * gp)
            dout[4 * k + 2] = -dbf * s * du + bf * (-c * du - s * dgp)
            dout[4 * k + 3] = dbf * c * du + bf * (-s * du + c * dgp)


@njit(cache=True, fastmath=FASTMATH)
def crack_stiffness_rows(cphi, sphi, KB, fp, M):
    """M[:4] = β f Kb L(θ) (4 × 8) at shaft phase φ (cos φ, sin φ), so that the crack's stiffness
    β f Lᵀ Kb L is the product of Lᵀ and M."""
    c, s, bf, _ = crack_phase(cphi, sphi, fp)
    for a in range(4):
        for k in range(2):
            u, du = bf * KB[a, 2 * k], bf * KB[a, 2 * k + 1]
            M[a, 4 * k] = c * u
            M[a, 4 * k + 1] = s * u
            M[a, 4 * k + 2] = -s * du
            M[a, 4 * k + 3] = c * du


@njit(cache=True, fastmath=FASTMATH)
def linear_matrix(AK, AC, AG, omega, AB):
    """AB = [AK | AC + Ω AG], so the linear part of the acceleration is one matrix–vector product."""
    n = AK.shape[0]
    for i in range(n):
        for j in range(n):
            AB[i, j] = AK[i, j]
            AB[i, n + j] = AC[i, j] + omega * AG[i, j]


@njit(cache=True, fastmath=FASTMATH)
def rhs(t, z, dz, AB, om_ref, AG, BB, f0, P, bidx, fp, kt, kw, kphi, qb, vb, fb, cidx, KB, CB):
    """dz/dt of the lateral model at time t (writes into dz) and the rub torque M_z.

    ``AB = linear_matrix(..., om_ref)``; off ``om_ref`` (inside a ramp step) Ω AG is corrected.
    """
    n = AB.shape[0]
    nz = 2 * n
    omega, domega, phi = speed_at(t, kt, kw, kphi)
    gather(z, n, bidx, qb, vb)
    mz = boundary_forces(qb, vb, omega, fp, fb)
    ramp = fp[FP_RAMP_TERM] != 0.0
    dw = omega - om_ref
    for i in range(n):
        dz[i] = z[n + i]
        acc = 0.0
        for j in range(nz):
            acc += AB[i, j] * z[j]
        if dw != 0.0:
            # Off the reference speed (inside a ramp step) the gyroscopic term needs its own product.
            g = 0.0
            for j in range(n):
                g += AG[i, j] * z[n + j]
            acc += dw * g
        acc = f0[i] - acc
        for j in range(N_FORCES):
            acc += BB[i, j] * fb[j]
        dz[n + i] = acc
    # Unbalance, all disks at once: a = Ω² (cos φ Pc + sin φ Ps) + Ω̇ (sin φ Pc − cos φ Ps) (MODEL.md §6.1,
    # mass centre at (x + e cos(φ+β), y + e sin(φ+β))); the ramp term is optional.
    c = np.cos(phi)
    s = np.sin(phi)
    w2 = omega * omega
    ac = w2 * c
    as_ = w2 * s
    if ramp:
        ac += domega * s
        as_ -= domega * c
    for i in range(n):
        dz[n + i] += ac * P[i, 0] + as_ * P[i, 1]
    if fp[FP_CRACK_ON] != 0.0:
        crack_force(c, s, KB, fp, z, cidx, fb, fb, False)  # fb is free again: the crack's force on its 8 DOFs
        for i in range(n):
            acc = 0.0
            for r in range(8):
                acc += CB[i, r] * fb[r]
            dz[n + i] += acc
    return mz


@njit(cache=True, fastmath=FASTMATH)
def boundary_jacobian(omega, qb, vb, fp, dfq, dfv, dfw, with_omega):
    """Forward-difference Jacobian of each boundary node's force law.

    Each law depends only on its own node's (x, y, ẋ, ẏ) — for the rub, relative to the stator — and on Ω,
    so the Jacobian is block diagonal: dfq[k, r, c] = ∂F_r/∂q_c and dfv[k, r, c] = ∂F_r/∂v_c for node k,
    rows r = (Fx, Fy), columns c = (x, y); dfw[k, r] = ∂F_r/∂Ω (only computed ``with_omega``, i.e. on a
    ramp, where it is used). The stator's own force is minus the rub's, which the caller applies.
    """
    dq = 1e-7 * fp[FP_C]
    dv = 1e-7 * fp[FP_C] * max(omega, 10.0)
    dw = 1e-7 * max(omega, 10.0)
    sx, sy, svx, svy = stator_state(qb, vb, fp)
    for k in range(3):
        x, y, vx, vy = qb[2 * k], qb[2 * k + 1], vb[2 * k], vb[2 * k + 1]
        if k == 2:
            x, y, vx, vy = x - sx, y - sy, vx - svx, vy - svy
        f0x, f0y, _ = node_force(k, x, y, vx, vy, omega, fp)
        for c in range(2):
            if c == 0:
                fx, fy, _ = node_force(k, x + dq, y, vx, vy, omega, fp)
            else:
                fx, fy, _ = node_force(k, x, y + dq, vx, vy, omega, fp)
            dfq[k, 0, c] = (fx - f0x) / dq
            dfq[k, 1, c] = (fy - f0y) / dq
            if c == 0:
                fx, fy, _ = node_force(k, x, y, vx + dv, vy, omega, fp)
            else:
                fx, fy, _ = node_force(k, x, y, vx, vy + dv, omega, fp)
            dfv[k, 0, c] = (fx - f0x) / dv
            dfv[k, 1, c] = (fy - f0y) / dv
        if with_omega:
            fx, fy, _ = node_force(k, x, y, vx, vy, omega + dw, fp)
            dfw[k, 0] = (fx - f0x) / dw
            dfw[k, 1] = (fy - f0y) / dw


@njit(cache=True, fastmath=FASTMATH)
def lu_factor(W, piv):
    """In-place LU with partial pivoting; returns False if singular."""
    n = W.shape[0]
    for k in range(n):
        p = k
        big = abs(W[k, k])
        for i in range(k + 1, n):
            if abs(W[i, k]) > big:
                big = abs(W[i, k])
                p = i
        if big == 0.0:
            return False
        piv[k] = p
        if p != k:
            for j in range(n):
                tmp = W[k, j]
                W[k, j] = W[p, j]
                W[p, j] = tmp
        inv = 1.0 / W[k, k]
        for i in range(k + 1, n):
            W[i, k] *= inv
            f = W[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    W[i, j] -= f * W[k, j]
    return True


@njit(cache=True, fastmath=FASTMATH)
def lu_solve(W, piv, b):
    """Solve W x = b in place given `lu_factor` output (column-oriented substitutions: axpy inner loops)."""
    n = W.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for j in range(n):
        bj = b[j]
        for i in range(j + 1, n):
            b[i] -= W[i, j] * bj
    for j in range(n - 1, -1, -1):
        b[j] /= W[j, j]
        bj = b[j]
        for i in range(j):
            b[i] -= W[i, j] * bj


@njit(cache=True, fastmath=FASTMATH)
def torsion_accel(theta, dtheta, mz, tw2, tc, tg, out):
    """Modal torsional acceleration θ̈_k = −ω_k² θ_k − 2ζ_kω_k θ̇_k + g_k M_z."""
    for k in range(theta.shape[0]):
        out[k] = -tw2[k] * theta[k] - tc[k] * dtheta[k] + tg[k] * mz


@njit(cache=True)
def torsion_step(theta, dtheta, h, m0, m1, tw2, tc, tg):
    """Advance each torsional mode exactly over h for a torque varying linearly from m0 to m1 (in place).

    θ̈ + c θ̇ + ω² θ = g (m0 + (m1 − m0) s/h): particular solution A + B s plus the homogeneous solution on
    the (possibly complex) roots λ1,2 of λ² + c λ + ω² = 0.
    """
    for k in range(theta.shape[0]):
        w2, c, g = tw2[k], tc[k], tg[k]
        slope = g * (m1 - m0) / h
        B = slope / w2
        A = (g * m0 - c * B) / w2
        y0 = theta[k] - A
        v0 = dtheta[k] - B
        disc = complex(c * c - 4.0 * w2)
        root = np.sqrt(disc)
        if abs(root) < 1e-9 * np.sqrt(w2):
            root = complex(1e-9 * np.sqrt(w2))  # critically damped: split the double root slightly
        l1 = 0.5 * (-c + root)
        l2 = 0.5 * (-c - root)
        c1 = (v0 - l2 * y0) / (l1 - l2)
        c2 = y0 - c1
        e1 = np.exp(l1 * h)
        e2 = np.exp(l2 * h)
        theta[k] = (c1 * e1 + c2 * e2).real + A + B * h
        dtheta[k] = (c1 * l1 * e1 + c2 * l2 * e2).real + B


@njit(cache=True)
def _phase_crossing(t0, t1, target, kt, kw, kphi):
    """Time in [t0, t1] where φ(t) = target, by bisection on the exact phase (φ is monotone)."""
    a, b = t0, t1
    tm = 0.5 * (a + b)
    for _ in range(60):
        tm = 0.5 * (a + b)
        _, _, ph = speed_at(tm, kt, kw, kphi)
        if ph < target:
            a = tm
        else:
            b = tm
        if b - a <= 1e-15 * max(1.0, abs(tm)):
            break
    return 0.5 * (a + b)


@njit(cache=True, fastmath=FASTMATH)
def _emit(zp, fzp, z, fz, tqp, tqdp, tq, tqd, ta_p, ta, h, theta, out, row):
    """Hermite-interpolate lateral and torsional state at fraction theta of the last step into out[row].

    out[row] = [q_lat, q_tors, v_lat, v_tors] (the reduced-model coordinate order). Takes the row index
    rather than a row view: creating a view per sample costs more than the interpolation itself.
    """
    n = z.shape[0] // 2
    nt = tq.shape[0]
    t2 = theta * theta
    t3 = t2 * theta
    h00 = 2 * t3 - 3 * t2 + 1
    h10 = (t3 - 2 * t2 + theta) * h
    h01 = -2 * t3 + 3 * t2
    h11 = (t3 - t2) * h
    for i in range(n):
        out[row, i] = h00 * zp[i] + h10 * fzp[i] + h01 * z[i] + h11 * fz[i]
        out[row, n + nt + i] = h00 * zp[n + i] + h10 * fzp[n + i] + h01 * z[n + i] + h11 * fz[n + i]
    for k in range(nt):
        out[row, n + k] = h00 * tqp[k] + h10 * tqdp[k] + h01 * tq[k] + h11 * tqd[k]
        out[row, 2 * n + nt + k] = h00 * tqdp[k] + h10 * ta_p[k] + h01 * tqd[k] + h11 * ta[k]


@njit(cache=True, fastmath=FASTMATH)
def advance(z, fz, zp, fzp, tors, ts, ist, AK, AC, AG, BB, f0, P, bidx, fp, cidx, KB, CB, tw2, tc, tg,
            kt, kw, kphi, tab_a, tab_c, tab_m, tab_e, tab_alpha, tab_gi, tab_newf, gamma, elo, scale,
            fs, sample_end, out, kp_t, kp_z, stats):
    """Integrate until every output sample with index < sample_end has been produced.

    Samples lie on the absolute grid k/fs and come from the Hermite interpolant between steps; the steps
    themselves never depend on where a chunk ends, so results do not depend on chunk length.

    Parameters (arrays are updated in place)
    ----------------------------------------
    z, fz : lateral state and its derivative at ts[TS_T]; zp, fzp: the same at the previous step.
    tors : (6, nt) torsional modal state, rows [θ, θ̇, θ̈] now and the same at the previous step.
    ts, ist : float and integer solver state (see TS_* and IS_*).
    out : (≥ sample_end − ist[IS_NEXT_SAMPLE], 2(n + nt)) sample buffer, rows as in `_emit`.
    kp_t, kp_z : once-per-revolution (keyphasor, φ = 2πk) instants and states found during this call.
    stats : float buffer: [0] max journal eccentricity ratio seen at steps, [1] rub torque at ts[TS_T].

    Returns
    -------
    (n_samples_written, n_keyphasor_written)
    """
    n = AK.shape[0]
    nz = 2 * n
    s = tab_m.shape[0]
    K = np.empty((s, nz))
    Y = np.empty(nz)
    F = np.empty(nz)
    F2 = np.empty(nz)
    dfdt = np.empty(nz)
    znew = np.empty(nz)
    rq = np.empty(n)
    tmp = np.empty(nz)
    W = np.empty((n, n))
    AB = np.empty((n, 2 * n))
    Jq = np.empty((n, n))
    Jv = np.empty((n, n))
    piv = np.empty(n, dtype=np.int64)
    qb = np.empty(N_FORCES)
    vb = np.empty(N_FORCES)
    fb = np.empty(N_FORCES)
    S = np.empty((4, 8))  # the crack's β f Kb L (`crack_stiffness_rows`)
    dfc = np.empty(8)  # its force's rate per radian of shaft phase
    crack = fp[FP_CRACK_ON] != 0.0
    flex = fp[FP_STATOR_FLEX] != 0.0
    dfq = np.empty((3, 2, 2))
    dfv = np.empty((3, 2, 2))
    dfw = np.empty((3, 2))
    tq, tqd, tqa = tors[0], tors[1], tors[2]
    tqp, tqdp, tqap = tors[3], tors[4], tors[5]
    rtol = fp[FP_RTOL]
    clear = fp[FP_C]
    n_out = 0
    n_kp = 0
    safety = 0.9

    while True:
        # Emit every sample that the last accepted step [tp, t] covers.
        t = ts[TS_T]
        tp = ts[TS_TPREV]
        hh = t - tp
        while ist[IS_NEXT_SAMPLE] < sample_end:
            tk = ist[IS_NEXT_SAMPLE] / fs
            if tk > t:
                break
            theta = 1.0 if hh <= 0.0 else (tk - tp) / hh
            _emit(zp, fzp, z, fz, tqp, tqdp, tq, tqd, tqap, tqa, hh, theta, out, n_out)
            n_out += 1
            ist[IS_NEXT_SAMPLE] += 1
        if ist[IS_NEXT_SAMPLE] >= sample_end:
            return n_out, n_kp

        # One adaptive step from t; never across a knot of the speed profile (Ω̇ jumps there).
        omega, domega, phi0 = speed_at(t, kt, kw, kphi)
        h_max = 2.0 * np.pi / max(omega, 1.0) / fp[FP_STEPS_PER_REV]
        h = min(ts[TS_H], h_max)
        t_knot = next_knot_after(t, kt)
        if t + h > t_knot:
            h = t_knot - t
        # Jacobian blocks at (t, z): Jq = ∂a/∂q, Jv = ∂a/∂v; forces act through BB's columns.
        gather(z, n, bidx, qb, vb)
        boundary_jacobian(omega, qb, vb, fp, dfq, dfv, dfw, domega != 0.0)
        linear_matrix(AK, AC, AG, omega, AB)
        cs = np.cos(phi0)
        sn = np.sin(phi0)
        cth = sth = 0.0  # the crack normal's direction (cos, sin)
        if crack:
            crack_stiffness_rows(cs, sn, KB, fp, S)
            crack_force(cs, sn, KB, fp, z, cidx, fb, dfc, True)
            cth, sth, _, _ = crack_phase(cs, sn, fp)
        for i in range(n):
            for j in range(n):
                Jq[i, j] = -AB[i, j]
                Jv[i, j] = -AB[i, n + j]
            for k in range(3):
                # The rub force acts on the rotor and, reversed, on a flexible stator (zero columns of BB
                # for a rigid one); it depends on the rotor's position minus the stator's.
                bx = BB[i, 2 * k]
                by = BB[i, 2 * k + 1]
                if k == 2:
                    bx -= BB[i, 6]
                    by -= BB[i, 7]
                for c in range(2):
                    col = bidx[2 * k + c]
                    jq = bx * dfq[k, 0, c] + by * dfq[k, 1, c]
                    jv = bx * dfv[k, 0, c] + by * dfv[k, 1, c]
                    Jq[i, col] += jq
                    Jv[i, col] += jv
                    if k == 2 and flex:
                        Jq[i, bidx[6 + c]] -= jq
                        Jv[i, bidx[6 + c]] -= jv
            if crack:
                # (CB Lᵀ)[i] then times β f Kb L: the crack's stiffness through its input columns.
                l0 = cth * CB[i, 0] + sth * CB[i, 1]
                l1 = cth * CB[i, 3] - sth * CB[i, 2]
                l2 = cth * CB[i, 4] + sth * CB[i, 5]
                l3 = cth * CB[i, 7] - sth * CB[i, 6]
                for c in range(8):
                    Jq[i, cidx[c]] += l0 * S[0, c] + l1 * S[1, c] + l2 * S[2, c] + l3 * S[3, c]
        # ∂f/∂t at fixed state: the unbalance rotates, and on a ramp Ω̇ changes gyroscopics and film forces.
        for i in range(n):
            dfdt[i] = 0.0
            acc = 0.0
            if domega != 0.0:
                for j in range(n):
                    acc -= AG[i, j] * z[n + j]
                for k in range(3):
                    bx = BB[i, 2 * k]
                    by = BB[i, 2 * k + 1]
                    if k == 2:
                        bx -= BB[i, 6]
                        by -= BB[i, 7]
                    acc += bx * dfw[k, 0] + by * dfw[k, 1]
                acc *= domega
            if crack:
                # The crack turns with the shaft: ∂/∂t (S q_c) = Ω dS/dφ q_c.
                for r in range(8):
                    acc += omega * CB[i, r] * dfc[r]
            dfdt[n + i] = acc
        ramp3 = 3.0 if fp[FP_RAMP_TERM] != 0.0 else 2.0
        w3 = omega * omega * omega
        dc = ramp3 * omega * domega * cs - w3 * sn
        ds = ramp3 * omega * domega * sn + w3 * cs
        for i in range(n):
            dfdt[n + i] += dc * P[i, 0] + ds * P[i, 1]

        en = 0.0
        while True:
            if h < fp[FP_H_MIN]:
                ist[IS_STATUS] = STATUS_STEP_TOO_SMALL
                return n_out, n_kp
            c = 1.0 / (gamma * h)
            # Second-order structure: (cI − J)[kq; kv] = [r1; r2] ⇔ (c²I − cJv − Jq) kv = c r2 + Jq r1.
            for i in range(n):
                for j in range(n):
                    W[i, j] = -c * Jv[i, j] - Jq[i, j]
                W[i, i] += c * c
            if not lu_factor(W, piv):
                h *= 0.5
                continue
            for st in range(s):
                if st == 0:
                    for i in range(nz):
                        F[i] = fz[i]
                elif tab_newf[st]:
                    for i in range(nz):
                        acc = z[i]
                        for j in range(st):
                            acc += tab_a[st, j] * K[j, i]
                        Y[i] = acc
                    rhs(t + tab_alpha[st] * h, Y, F, AB, omega, AG, BB, f0, P, bidx, fp, kt, kw, kphi, qb, vb,
                        fb, cidx, KB, CB)
                    ist[IS_FEVALS] += 1
                for i in range(nz):
                    acc = F[i] + tab_gi[st] * h * dfdt[i]
                    for j in range(st):
                        acc += tab_c[st, j] / h * K[j, i]
                    tmp[i] = acc
                for i in range(n):
                    acc = c * tmp[n + i]
                    for j in range(n):
                        acc += Jq[i, j] * tmp[j]
                    rq[i] = acc
                lu_solve(W, piv, rq)
                for i in range(n):
                    K[st, n + i] = rq[i]
                    K[st, i] = (tmp[i] + rq[i]) / c
            finite = True
            en = 0.0
            for i in range(nz):
                acc = z[i]
                e = 0.0
                for j in range(s):
                    acc += tab_m[j] * K[j, i]
                    e += tab_e[j] * K[j, i]
                znew[i] = acc
                if not np.isfinite(acc):
                    finite = False
                sc = rtol * (scale[i] + max(abs(z[i]), abs(acc)))
                en += (e / sc) ** 2
            en = np.sqrt(en / nz)
            if not finite or not np.isfinite(en):
                h *= 0.25
                ist[IS_REJECTED] += 1
                continue
            if en <= 1.0:
                break
            ist[IS_REJECTED] += 1
            h *= max(0.2, safety * en ** (-1.0 / elo))

        # Accept.
        t_new = t + h
        if t_knot < np.inf and t_new > t_knot - 1e-15 * max(1.0, t_knot):
            t_new = t_knot
        mz1 = rhs(t_new, znew, F2, AB, omega, AG, BB, f0, P, bidx, fp, kt, kw, kphi, qb, vb, fb, cidx, KB, CB)
        ist[IS_FEVALS] += 1
        for i in range(nz):
            zp[i] = z[i]
            fzp[i] = fz[i]
            z[i] = znew[i]
            fz[i] = F2[i]
            if not np.isfinite(F2[i]):
                ist[IS_STATUS] = STATUS_NONFINITE
        for k in range(tq.shape[0]):
            tqp[k] = tq[k]
            tqdp[k] = tqd[k]
            tqap[k] = tqa[k]
        torsion_step(tq, tqd, t_new - t, stats[1], mz1, tw2, tc, tg)
        torsion_accel(tq, tqd, mz1, tw2, tc, tg, tqa)
        stats[1] = mz1
        hh = t_new - t
        ts[TS_TPREV] = t
        ts[TS_T] = t_new
        ist[IS_STEPS] += 1
        if ist[IS_STATUS] != 0:
            return n_out, n_kp
        for k in range(2):
            ecc = np.sqrt(z[bidx[2 * k]] ** 2 + z[bidx[2 * k + 1]] ** 2) / clear
            if ecc > stats[0]:
                stats[0] = ecc
            # The clearance bounds the journal only for a film bearing; a linear support has no wall.
            if ecc > fp[FP_DIVERGENCE_EPS] and fp[FP_BEARING_MODEL] == 0.0:
                ist[IS_STATUS] = STATUS_ECCENTRICITY
                return n_out, n_kp
        # Step-size proposal: PI controller (Gustafsson) on accepted steps.
        en = max(en, 1e-10)
        fac = safety * en ** (-0.7 / elo) * ts[TS_ERR_OLD] ** (0.4 / elo)
        ts[TS_ERR_OLD] = en
        ts[TS_H] = hh * min(5.0, max(0.2, fac))
        # Keyphasor / Poincaré instants φ = 2π k within the step.
        _, _, phi1 = speed_at(t_new, kt, kw, kphi)
        while n_kp < kp_t.shape[0]:
            target = 2.0 * np.pi * ist[IS_NEXT_REV]
            if target > phi1:
                break
            if target >= phi0:
                tk = _phase_crossing(t, t_new, target, kt, kw, kphi)
                _emit(zp, fzp, z, fz, tqp, tqdp, tq, tqd, tqap, tqa, hh, (tk - t) / hh, kp_z, n_kp)
                kp_t[n_kp] = tk
                n_kp += 1
            ist[IS_NEXT_REV] += 1
