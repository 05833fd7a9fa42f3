"""numba kernel: right-hand side and adaptive Rosenbrock stepper on the reduced rotor model.

Everything here is plain arrays and scalars so that numba compiles it once (``cache=True``) and the loop
allocates nothing per step. The Python side (`rotor_rig.solver.simulator`) packs the model into the arrays
described in `pack_model` and keeps the integrator state between chunks.

State z = [q, v] (2n). Acceleration (MODEL.md §10, in reduced coordinates, everything premultiplied by M⁻¹):

    a = −AK q − (AC + Ω AG) v + f0 + Σ_disks U_d · F_unb,d(t) + BB · F_b(q_b, v_b, Ω) + tz · M_z

F_b stacks the journal forces of the two bearings and the rub force (6 components) acting on the boundary
coordinates ``bidx``; M_z is the rub friction torque feeding the torsional modes (one-way, MODEL.md §6.4).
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
FP_SIZE = 24

# Layout of the float solver-state vector `ts`.
TS_T, TS_TPREV, TS_H, TS_ERR_OLD, TS_H_OLD = 0, 1, 2, 3, 4
TS_SIZE = 5

# Layout of the integer solver-state vector `ist`.
IS_NEXT_SAMPLE, IS_STEPS, IS_REJECTED, IS_NEXT_REV, IS_STATUS, IS_FEVALS = 0, 1, 2, 3, 4, 5
IS_SIZE = 6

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


@njit(cache=True)
def boundary_forces(qb, vb, omega, fp, out):
    """Fill out[0:6] with the bearing and rub forces and return the rub torque M_z."""
    for k in range(2):
        x, y, vx, vy = qb[2 * k], qb[2 * k + 1], vb[2 * k], vb[2 * k + 1]
        if fp[FP_BEARING_MODEL] == 0.0:
            fx, fy = capone_force(x, y, vx, vy, omega, fp[FP_MU], fp[FP_R], fp[FP_L], fp[FP_C], fp[FP_EPSMAX])
            if fp[FP_BUSHING] != 0.0:
                bx, by = bushing_contact_force(x, y, vx, vy, fp[FP_C], fp[FP_BUSH_ONSET], fp[FP_BUSH_K],
                                               fp[FP_BUSH_C])
                fx += bx
                fy += by
        else:
            fx, fy = linear_bearing_force(x, y, vx, vy, fp[FP_KLIN], fp[FP_CLIN])
        out[2 * k] = fx
        out[2 * k + 1] = fy
    mz = 0.0
    if fp[FP_RUB_ON] != 0.0:
        fx, fy, mz, _pn, _pen = rub_force(qb[4], qb[5], vb[4], vb[5], omega, fp[FP_RUB_DELTA], fp[FP_RUB_K],
                                          fp[FP_RUB_F], fp[FP_RUB_ALPHA], fp[FP_RUB_R2], fp[FP_RUB_VEPS])
        out[4] = fx
        out[5] = fy
    else:
        out[4] = 0.0
        out[5] = 0.0
    return mz


@njit(cache=True)
def rhs(t, z, dz, AK, AC, AG, BB, f0, U, um, uph, tz, bidx, fp, kt, kw, kphi, qb, vb, fb):
    """dz/dt of the reduced model at time t (writes into dz)."""
    n = AK.shape[0]
    omega, domega, phi = speed_at(t, kt, kw, kphi)
    for j in range(6):
        qb[j] = z[bidx[j]]
        vb[j] = z[n + bidx[j]]
    mz = boundary_forces(qb, vb, omega, fp, fb)
    ramp = fp[FP_RAMP_TERM] != 0.0
    for i in range(n):
        dz[i] = z[n + i]
        acc = f0[i] + tz[i] * mz
        for j in range(n):
            acc -= AK[i, j] * z[j] + (AC[i, j] + omega * AG[i, j]) * z[n + j]
        for j in range(6):
            acc += BB[i, j] * fb[j]
        dz[n + i] = acc
    # Unbalance: mass centre at (x + e cos(φ+β), y + e sin(φ+β)) (MODEL.md §6.1).
    for d in range(um.shape[0]):
        c = np.cos(phi + uph[d])
        s = np.sin(phi + uph[d])
        fx = um[d] * omega * omega * c
        fy = um[d] * omega * omega * s
        if ramp:
            fx += um[d] * domega * s
            fy -= um[d] * domega * c
        for i in range(n):
            dz[n + i] += U[i, 2 * d] * fx + U[i, 2 * d + 1] * fy


@njit(cache=True)
def boundary_jacobian(t, z, AK, bidx, fp, kt, kw, kphi, qb, vb, fb, fb2, dfq, dfv):
    """Forward-difference Jacobian of the 6 boundary forces (and torque in row 6) w.r.t. q_b and v_b."""
    n = AK.shape[0]
    omega, _, _ = speed_at(t, kt, kw, kphi)
    for j in range(6):
        qb[j] = z[bidx[j]]
        vb[j] = z[n + bidx[j]]
    mz0 = boundary_forces(qb, vb, omega, fp, fb)
    dq = 1e-7 * fp[FP_C]
    dv = 1e-7 * fp[FP_C] * max(omega, 10.0)
    for j in range(6):
        keep = qb[j]
        qb[j] = keep + dq
        mz = boundary_forces(qb, vb, omega, fp, fb2)
        qb[j] = keep
        for i in range(6):
            dfq[i, j] = (fb2[i] - fb[i]) / dq
        dfq[6, j] = (mz - mz0) / dq
        keep = vb[j]
        vb[j] = keep + dv
        mz = boundary_forces(qb, vb, omega, fp, fb2)
        vb[j] = keep
        for i in range(6):
            dfv[i, j] = (fb2[i] - fb[i]) / dv
        dfv[6, j] = (mz - mz0) / dv


@njit(cache=True)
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


@njit(cache=True)
def lu_solve(W, piv, b):
    """Solve W x = b in place given `lu_factor` output."""
    n = W.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        acc = b[i]
        for j in range(i):
            acc -= W[i, j] * b[j]
        b[i] = acc
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= W[i, j] * b[j]
        b[i] = acc / W[i, i]


@njit(cache=True)
def hermite(z0, f0, z1, f1, h, theta, out):
    """Cubic Hermite interpolant of (z, ż) between two steps at fraction theta of the step."""
    t2 = theta * theta
    t3 = t2 * theta
    h00 = 2 * t3 - 3 * t2 + 1
    h10 = t3 - 2 * t2 + theta
    h01 = -2 * t3 + 3 * t2
    h11 = t3 - t2
    for i in range(z0.shape[0]):
        out[i] = h00 * z0[i] + h10 * h * f0[i] + h01 * z1[i] + h11 * h * f1[i]


@njit(cache=True)
def _phase_crossing(t0, t1, target, kt, kw, kphi):
    """Time in [t0, t1] where φ(t) = target (φ monotone); bisection refined by Newton on the exact φ."""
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


@njit(cache=True)
def advance(z, fz, zp, fzp, ts, ist, AK, AC, AG, BB, f0, U, um, uph, tz, bidx, fp, kt, kw, kphi,
            tab_a, tab_c, tab_m, tab_e, tab_alpha, tab_gi, tab_newf, gamma, elo, scale,
            fs, sample_end, out, kp_t, kp_z, stats):
    """Integrate until every probe sample with index < sample_end has been produced.

    Samples lie on the absolute grid k/fs and come from the Hermite interpolant between steps; the steps
    themselves never depend on where a chunk ends, so results do not depend on chunk length.

    Parameters (arrays are updated in place)
    ----------------------------------------
    z, fz : current state and its derivative at ts[TS_T]; zp, fzp: the same at the previous step.
    ts, ist : float and integer solver state (see TS_* and IS_*).
    out : (≥ sample_end − ist[IS_NEXT_SAMPLE], 2n) probe-sample buffer.
    kp_t, kp_z : once-per-revolution (keyphasor, φ = 2πk) times and states found during this call.
    stats : float buffer: [0] max journal eccentricity ratio seen on steps.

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
    err = np.empty(nz)
    rq = np.empty(n)
    W = np.empty((n, n))
    Jq = np.empty((n, n))
    Jv = np.empty((n, n))
    piv = np.empty(n, dtype=np.int64)
    qb = np.empty(6)
    vb = np.empty(6)
    fb = np.empty(6)
    fb2 = np.empty(6)
    dfq = np.empty((7, 6))
    dfv = np.empty((7, 6))
    tmp = np.empty(nz)
    rtol = fp[FP_RTOL]
    clear = fp[FP_C]
    n_out = 0
    n_kp = 0
    safety = 0.9

    while True:
        # Emit every sample that the last accepted step [tp, t] covers.
        t = ts[TS_T]
        tp = ts[TS_TPREV]
        while ist[IS_NEXT_SAMPLE] < sample_end:
            tk = ist[IS_NEXT_SAMPLE] / fs
            if tk > t:
                break
            hh = t - tp
            theta = 1.0 if hh <= 0.0 else (tk - tp) / hh
            hermite(zp, fzp, z, fz, hh, theta, out[n_out])
            n_out += 1
            ist[IS_NEXT_SAMPLE] += 1
        if ist[IS_NEXT_SAMPLE] >= sample_end:
            return n_out, n_kp

        # One adaptive step from t.
        omega, _, phi0 = speed_at(t, kt, kw, kphi)
        h_max = 2.0 * np.pi / max(omega, 1.0) / fp[FP_STEPS_PER_REV]
        h = min(ts[TS_H], h_max)
        t_knot = next_knot_after(t, kt)
        if t + h > t_knot:
            h = t_knot - t
        # Jacobian blocks at (t, z): Jq = ∂a/∂q, Jv = ∂a/∂v.
        boundary_jacobian(t, z, AK, bidx, fp, kt, kw, kphi, qb, vb, fb, fb2, dfq, dfv)
        for i in range(n):
            for j in range(n):
                Jq[i, j] = -AK[i, j]
                Jv[i, j] = -(AC[i, j] + omega * AG[i, j])
            for jb in range(6):
                col = bidx[jb]
                aq = tz[i] * dfq[6, jb]
                av = tz[i] * dfv[6, jb]
                for ib in range(6):
                    aq += BB[i, ib] * dfq[ib, jb]
                    av += BB[i, ib] * dfv[ib, jb]
                Jq[i, col] += aq
                Jv[i, col] += av
        # ∂f/∂t by a forward difference inside the step (speed profile kinks are step boundaries).
        dt_fd = max(1e-6 * h, 1e-12 * max(1.0, abs(t)))
        rhs(t + dt_fd, z, F2, AK, AC, AG, BB, f0, U, um, uph, tz, bidx, fp, kt, kw, kphi, qb, vb, fb)
        for i in range(nz):
            dfdt[i] = (F2[i] - fz[i]) / dt_fd
        ist[IS_FEVALS] += 1

        while True:
            if h < fp[FP_H_MIN]:
                ist[IS_STATUS] = 3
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
                    rhs(t + tab_alpha[st] * h, Y, F, AK, AC, AG, BB, f0, U, um, uph, tz, bidx, fp, kt, kw,
                        kphi, qb, vb, fb)
                    ist[IS_FEVALS] += 1
                for i in range(nz):
                    acc = F[i] + tab_gi[st] * h * dfdt[i]
                    for j in range(st):
                        acc += tab_c[st, j] / h * K[j, i]
                    tmp[i] = acc
                # r1 = tmp[:n], r2 = tmp[n:]
                for i in range(n):
                    acc = c * tmp[n + i]
                    for j in range(n):
                        acc += Jq[i, j] * tmp[j]
                    rq[i] = acc
                lu_solve(W, piv, rq)
                for i in range(n):
                    K[st, n + i] = rq[i]
                    K[st, i] = (tmp[i] + rq[i]) / c
            for i in range(nz):
                acc = z[i]
                e = 0.0
                for j in range(s):
                    acc += tab_m[j] * K[j, i]
                    e += tab_e[j] * K[j, i]
                znew[i] = acc
                err[i] = e
            en = 0.0
            finite = True
            for i in range(nz):
                if not np.isfinite(znew[i]):
                    finite = False
                sc = rtol * (scale[i] + max(abs(z[i]), abs(znew[i])))
                en += (err[i] / sc) ** 2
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
        if t_new > t_knot - 1e-15 * max(1.0, t_knot) and t_knot < np.inf:
            t_new = t_knot
        rhs(t_new, znew, F2, AK, AC, AG, BB, f0, U, um, uph, tz, bidx, fp, kt, kw, kphi, qb, vb, fb)
        ist[IS_FEVALS] += 1
        for i in range(nz):
            zp[i] = z[i]
            fzp[i] = fz[i]
            z[i] = znew[i]
            fz[i] = F2[i]
            if not np.isfinite(F2[i]):
                ist[IS_STATUS] = STATUS_NONFINITE
        ts[TS_TPREV] = t
        ts[TS_T] = t_new
        ist[IS_STEPS] += 1
        if ist[IS_STATUS] != 0:
            return n_out, n_kp
        for k in range(2):
            ecc = np.sqrt(z[bidx[2 * k]] ** 2 + z[bidx[2 * k + 1]] ** 2) / clear
            if ecc > stats[0]:
                stats[0] = ecc
            if ecc > fp[FP_DIVERGENCE_EPS]:
                ist[IS_STATUS] = STATUS_ECCENTRICITY
                return n_out, n_kp
        # Step-size proposal: PI controller (Gustafsson) on accepted steps.
        en = max(en, 1e-10)
        fac = safety * en ** (-0.7 / elo) * ts[TS_ERR_OLD] ** (0.4 / elo)
        fac = min(5.0, max(0.2, fac))
        ts[TS_ERR_OLD] = en
        ts[TS_H_OLD] = h
        ts[TS_H] = h * fac
        # Keyphasor / Poincaré instants φ = 2π k within the step.
        _, _, phi1 = speed_at(t_new, kt, kw, kphi)
        while n_kp < kp_t.shape[0]:
            target = 2.0 * np.pi * ist[IS_NEXT_REV]
            if target > phi1:
                break
            if target >= phi0:
                tk = _phase_crossing(t, t_new, target, kt, kw, kphi)
                theta = (tk - t) / h
                hermite(zp, fzp, z, fz, h, theta, kp_z[n_kp])
                kp_t[n_kp] = tk
                n_kp += 1
            ist[IS_NEXT_REV] += 1
