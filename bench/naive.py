"""The naive baseline: the full FE model (every free DOF, no reduction) under scipy's RK45.

This is what one would write first, following the paper (ode45 on the full model): a numpy right-hand side
calling the same force laws, integrated with an explicit adaptive Runge–Kutta method. Its step is held to
about a microsecond by the stiffest FE and oil-film modes (MODEL.md §11.1).
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from rotor_rig.fe.assembly import THZ, X, Y, dof
from rotor_rig.forces import bushing_contact_force, capone_force, rub_force
from rotor_rig.linear import static_deflection
from rotor_rig.model import RotorModel
from rotor_rig.speed import RPM


def full_model_rtf(model: RotorModel, speed_rpm: float, duration_s: float, rtol: float = 1e-6) -> dict:
    """Integrate the full model at constant speed from the static equilibrium; return RTF and steps."""
    cfg = model.config
    b, r = cfg.bearing, cfg.rub
    free = np.concatenate([model.lateral, model.torsional])
    n = len(free)
    pos = {g: i for i, g in enumerate(free)}
    M = model.M[np.ix_(free, free)]
    Minv = np.linalg.inv(M)
    K = model.K[np.ix_(free, free)]
    C = model.C[np.ix_(free, free)]
    G = model.G[np.ix_(free, free)]
    omega = speed_rpm * RPM
    D = C + omega * G
    fg = model.f_gravity[free]
    bear = [(pos[dof(nd, X)], pos[dof(nd, Y)]) for nd in model.bearing_nodes]
    rx, ry, rz = pos[dof(model.rub_node, X)], pos[dof(model.rub_node, Y)], pos[dof(model.rub_node, THZ)]
    unb = [(pos[dof(u.node, X)], pos[dof(u.node, Y)], u.moment, u.phase_rad) for u in model.unbalances]

    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        q, v = z[:n], z[n:]
        f = fg.copy()
        for ix, iy in bear:
            fx, fy = capone_force(q[ix], q[iy], v[ix], v[iy], omega, b.viscosity, b.radius, b.length,
                                  b.clearance, b.eps_max)
            bx, by = bushing_contact_force(q[ix], q[iy], v[ix], v[iy], b.clearance, b.bushing_onset,
                                           b.bushing_stiffness, b.bushing_damping)
            f[ix] += fx + bx
            f[iy] += fy + by
        fx, fy, mz, _, _ = rub_force(q[rx], q[ry], v[rx], v[ry], omega, r.clearance, r.stiffness, r.friction,
                                     r.dissipation, cfg.disk2.radius, r.friction_velocity)
        f[rx] += fx
        f[ry] += fy
        f[rz] += mz
        for ix, iy, me, beta in unb:
            f[ix] += me * omega**2 * np.cos(omega * t + beta)
            f[iy] += me * omega**2 * np.sin(omega * t + beta)
        return np.concatenate([v, Minv @ (f - K @ q - D @ v)])

    z0 = np.zeros(2 * n)
    z0[:n] = static_deflection(model, speed_rpm)[free]
    wall = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, duration_s), z0, method="RK45", rtol=rtol, atol=1e-9 * b.clearance)
    wall = time.perf_counter() - wall
    steps = len(sol.t) - 1
    revs = duration_s * speed_rpm / 60.0
    return {"rtf": duration_s / wall, "steps_per_rev": steps / revs, "dof": n, "wall_s": wall,
            "success": bool(sol.success)}
