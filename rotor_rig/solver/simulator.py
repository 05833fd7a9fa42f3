"""`Simulator`: advances the reduced rotor model chunk by chunk and returns resampled output.

The integrator (`rotor_rig.solver.kernel.advance`) takes adaptive Rosenbrock steps whose sizes never depend
on where a chunk ends; output samples lie on the absolute grid k / fs and come from the cubic Hermite
interpolant between steps (MODEL.md §11.3). Hence one 1-s chunk and a hundred 10-ms chunks give the same
samples, and the state can be snapshotted and restored exactly.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError, DivergenceError
from ..fe.assembly import X, Y, dof
from ..linear import solve_with_prescribed, static_deflection
from ..reduced_model import ReducedModel, rub_torque_input
from ..speed import RPM, SpeedProfile
from . import kernel as kn
from .tableaus import TABLEAUS


@dataclass(frozen=True)
class SimState:
    """Complete integrator state (copies); `Simulator.restore` resumes from it bit for bit."""

    t_s: float
    z: np.ndarray
    fz: np.ndarray
    z_prev: np.ndarray
    fz_prev: np.ndarray
    ts: np.ndarray
    ist: np.ndarray
    max_eccentricity_ratio: float


@dataclass(frozen=True)
class Chunk:
    """Output of one `Simulator.advance` call.

    Attributes
    ----------
    t_s : numpy.ndarray
        Sample times (s), on the grid k / fs_hz.
    q, v : numpy.ndarray
        Reduced coordinates and velocities at the samples, shape (N, n).
    fs_hz : float
    keyphasor_t_s : numpy.ndarray
        Instants where φ = 2πk (once per revolution) within the chunk's steps.
    keyphasor_q, keyphasor_v : numpy.ndarray
        Reduced state at those instants (exact Poincaré section, independent of the output rate).
    speed_rad_s, phase_rad : numpy.ndarray
        Ω and φ at the samples.
    """

    t_s: np.ndarray
    q: np.ndarray
    v: np.ndarray
    fs_hz: float
    keyphasor_t_s: np.ndarray
    keyphasor_q: np.ndarray
    keyphasor_v: np.ndarray
    speed_rad_s: np.ndarray
    phase_rad: np.ndarray


@dataclass
class SolverStats:
    """Work counters since construction (or the last restore)."""

    steps: int = 0
    rejected: int = 0
    rhs_evaluations: int = 0
    wall_s: float = 0.0
    simulated_s: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def rtf(self) -> float:
        """Real-time factor: simulated seconds per wall-clock second."""
        return self.simulated_s / self.wall_s if self.wall_s > 0 else float("nan")


class Simulator:
    """Time integration of a `ReducedModel` under a `SpeedProfile`.

    Parameters
    ----------
    reduced : ReducedModel
    profile : SpeedProfile
        Commanded speed; its start speed sets the static equilibrium the run starts from.
    fs_hz : float, optional
        Output sample rate (default ``solver.probe_rate_hz``).
    rtol : float, optional
        Relative tolerance (default ``solver.rtol``).
    method : str, optional
        ``"rodas4"`` or ``"rodas3"`` (default ``solver.method``).
    steps_per_rev_min : float, optional
        The step never exceeds T_rev / steps_per_rev_min (default ``solver.steps_per_rev_min``).
    """

    def __init__(self, reduced: ReducedModel, profile: SpeedProfile, *, fs_hz: float | None = None,
                 rtol: float | None = None, method: str | None = None,
                 steps_per_rev_min: float | None = None) -> None:
        cfg = reduced.model.config
        sc = cfg.solver
        self.reduced = reduced
        self.fs_hz = float(sc.probe_rate_hz if fs_hz is None else fs_hz)
        if not (self.fs_hz > 0 and np.isfinite(self.fs_hz)):
            raise ConfigError("solver.probe_rate_hz", fs_hz, "a finite number > 0 (Hz)")
        self.rtol = float(sc.rtol if rtol is None else rtol)
        self._tab = TABLEAUS[sc.method if method is None else method]
        self._profile = profile
        start_rpm = float(profile.knots_omega[0] / RPM)
        if cfg.bearing.model == "capone" and start_rpm < sc.min_speed_rpm:
            raise ConfigError("speed", start_rpm,
                              f"the oil film needs a start speed >= solver.min_speed_rpm = {sc.min_speed_rpm:g} rpm")
        if profile.max_rpm() > sc.max_speed_rpm:
            raise ConfigError("speed", profile.max_rpm(), f"at most solver.max_speed_rpm = {sc.max_speed_rpm:g} rpm")
        self._pack(reduced, steps_per_rev_min if steps_per_rev_min is not None else sc.steps_per_rev_min)
        n = reduced.n
        z0 = np.zeros(2 * n)
        z0[:n] = self.static_reduced_state(start_rpm)
        self._z = z0
        self._fz = np.empty(2 * n)
        self._eval_rhs(profile.knots_t[0], self._z, self._fz)
        self._zp = self._z.copy()
        self._fzp = self._fz.copy()
        self._ts = np.zeros(kn.TS_SIZE)
        self._ts[kn.TS_T] = self._ts[kn.TS_TPREV] = profile.knots_t[0]
        self._ts[kn.TS_H] = 2 * np.pi / max(profile.knots_omega[0], 1.0) / 256
        self._ts[kn.TS_ERR_OLD] = 1.0
        self._ist = np.zeros(kn.IS_SIZE, dtype=np.int64)
        self._ist[kn.IS_NEXT_SAMPLE] = int(np.ceil(profile.knots_t[0] * self.fs_hz - 1e-9))
        self._ist[kn.IS_NEXT_REV] = int(np.floor(profile.knots_phase[0] / (2 * np.pi))) + 1
        self._stats = np.zeros(1)
        self.stats = SolverStats()

    # -- set-up --------------------------------------------------------------------------------------
    def _pack(self, red: ReducedModel, steps_per_rev: float) -> None:
        cfg = red.model.config
        b, r = cfg.bearing, cfg.rub
        Minv = np.linalg.inv(red.M)
        n = red.n
        self._AK = np.ascontiguousarray(Minv @ red.K)
        self._AC = np.ascontiguousarray(Minv @ red.C)
        self._AG = np.ascontiguousarray(Minv @ red.G)
        B = np.zeros((n, 6))
        bidx = np.asarray(red.bidx, dtype=np.int64)
        for j in range(6):
            B[bidx[j], j] = 1.0
        if bidx[4] in bidx[:4]:
            B[:, 4:] = 0.0
            for j in (4, 5):
                B[bidx[j], j] = 1.0  # rub on a bearing node: forces add on the same coordinate
        self._BB = np.ascontiguousarray(Minv @ B)
        self._bidx = bidx
        self._f0 = Minv @ red.f_gravity
        nd = len(red.model.unbalances)
        U = np.zeros((n, 2 * nd))
        for d, u in enumerate(red.model.unbalances):
            U[:, 2 * d] = Minv @ red.physical(u.node, X)
            U[:, 2 * d + 1] = Minv @ red.physical(u.node, Y)
        self._U = U
        self._um = np.array([u.moment for u in red.model.unbalances])
        self._uph = np.array([u.phase_rad for u in red.model.unbalances])
        self._tz = Minv @ rub_torque_input(red)
        fp = np.zeros(kn.FP_SIZE)
        fp[kn.FP_BEARING_MODEL] = 0.0 if b.model == "capone" else 1.0
        fp[kn.FP_MU], fp[kn.FP_R], fp[kn.FP_L], fp[kn.FP_C] = b.viscosity, b.radius, b.length, b.clearance
        fp[kn.FP_EPSMAX] = b.eps_max
        fp[kn.FP_KLIN], fp[kn.FP_CLIN] = b.linear_stiffness, b.linear_damping
        fp[kn.FP_BUSHING] = 1.0 if b.bushing else 0.0
        fp[kn.FP_BUSH_ONSET], fp[kn.FP_BUSH_K], fp[kn.FP_BUSH_C] = b.bushing_onset, b.bushing_stiffness, \
            b.bushing_damping
        fp[kn.FP_RUB_ON] = 1.0 if r.enabled else 0.0
        fp[kn.FP_RUB_DELTA], fp[kn.FP_RUB_K], fp[kn.FP_RUB_F] = r.clearance, r.stiffness, r.friction
        fp[kn.FP_RUB_ALPHA], fp[kn.FP_RUB_VEPS] = r.dissipation, r.friction_velocity
        rub_disk = cfg.disk2 if cfg.disk2.node == r.node else cfg.disk1 if cfg.disk1.node == r.node else None
        fp[kn.FP_RUB_R2] = rub_disk.radius if rub_disk is not None else cfg.shaft.diameter / 2
        fp[kn.FP_RAMP_TERM] = 1.0 if cfg.unbalance.ramp_term else 0.0
        fp[kn.FP_RTOL] = self.rtol
        fp[kn.FP_STEPS_PER_REV] = steps_per_rev
        fp[kn.FP_DIVERGENCE_EPS] = cfg.solver.divergence_eps
        fp[kn.FP_H_MIN] = 1e-10
        self._fp = fp
        # Error scale: each coordinate's typical amplitude, so the tolerance is relative to the motion
        # it can have rather than to its (often near-zero) current value.
        T = red.T
        scale = np.empty(2 * n)
        lat_rows = red.model.lateral
        tors_rows = red.model.torsional
        w_ref = max(float(self._profile.knots_omega.max()), 100.0)
        for k in range(n):
            if k < red.n_lateral:
                amp = np.abs(T[lat_rows, k][::2]).max()  # translational rows (x, y of each node)
                typ = b.clearance / max(amp, 1e-12) if k >= 6 else b.clearance
            else:
                typ = 1e-5 / max(np.abs(T[tors_rows, k]).max(), 1e-12)
            scale[k] = typ
            scale[n + k] = typ * w_ref
        self._scale = scale

    def static_reduced_state(self, speed_rpm: float) -> np.ndarray:
        """Reduced coordinates of the static equilibrium at ``speed_rpm`` (journals at their §9.4 positions)."""
        red = self.reduced
        model = red.model
        q_full = static_deflection(model, speed_rpm)
        if model.config.bearing.model == "linear":
            n_lat = red.n_lateral
            Kb = np.zeros((red.n, red.n))
            for j in range(4):
                Kb[red.bidx[j], red.bidx[j]] = model.config.bearing.linear_stiffness
            eta = np.zeros(red.n)
            eta[:n_lat] = np.linalg.solve((red.K + Kb)[:n_lat, :n_lat], red.f_gravity[:n_lat])
            return eta
        # CB is exact in statics: prescribe the bearing coordinates, solve for the rest.
        prescribed = {int(red.bidx[j]): float(q_full[dof(node, k)])
                      for j, (node, k) in enumerate([(model.bearing_nodes[0], X), (model.bearing_nodes[0], Y),
                                                     (model.bearing_nodes[1], X), (model.bearing_nodes[1], Y)])}
        eta = np.zeros(red.n)
        n_lat = red.n_lateral
        eta[:n_lat] = solve_with_prescribed(red.K[:n_lat, :n_lat], red.f_gravity[:n_lat], prescribed)
        return eta

    def _eval_rhs(self, t: float, z: np.ndarray, dz: np.ndarray) -> None:
        p = self._profile
        kn.rhs(t, z, dz, self._AK, self._AC, self._AG, self._BB, self._f0, self._U, self._um, self._uph,
               self._tz, self._bidx, self._fp, p.knots_t, p.knots_omega, p.knots_phase, np.empty(6), np.empty(6),
               np.empty(6))

    # -- stepping --------------------------------------------------------------------------------------
    @property
    def t_s(self) -> float:
        """Time of the next output sample (s): where the next chunk starts."""
        return self._ist[kn.IS_NEXT_SAMPLE] / self.fs_hz

    @property
    def profile(self) -> SpeedProfile:
        return self._profile

    @property
    def max_eccentricity_ratio(self) -> float:
        """Largest journal eccentricity ratio seen at a step so far."""
        return float(self._stats[0])

    def advance(self, duration_s: float) -> Chunk:
        """Integrate one chunk of ``duration_s`` (rounded to whole samples) and return its output.

        Raises
        ------
        DivergenceError
            If the state becomes non-finite or a journal leaves ``solver.divergence_eps`` × clearance.
        """
        n_samples = int(round(duration_s * self.fs_hz))
        if n_samples < 0 or not np.isfinite(duration_s):
            raise ConfigError("duration_s", duration_s, "a finite number >= 0 (s)")
        return self.advance_samples(n_samples)

    def advance_samples(self, n_samples: int) -> Chunk:
        """Integrate until ``n_samples`` more output samples exist; see `advance`."""
        n = self.reduced.n
        k0 = int(self._ist[kn.IS_NEXT_SAMPLE])
        out = np.empty((n_samples, 2 * n))
        p = self._profile
        t_end = (k0 + n_samples) / self.fs_hz
        revs = (p.phase(t_end + 0.05) - p.phase(self._ts[kn.TS_TPREV])) / (2 * np.pi)
        n_kp = int(revs) + 8
        kp_t = np.empty(n_kp)
        kp_z = np.empty((n_kp, 2 * n))
        tab = self._tab
        steps0, fev0 = int(self._ist[kn.IS_STEPS]), int(self._ist[kn.IS_FEVALS])
        rej0 = int(self._ist[kn.IS_REJECTED])
        wall0 = time.perf_counter()
        got, got_kp = kn.advance(
            self._z, self._fz, self._zp, self._fzp, self._ts, self._ist, self._AK, self._AC, self._AG, self._BB,
            self._f0, self._U, self._um, self._uph, self._tz, self._bidx, self._fp, p.knots_t, p.knots_omega,
            p.knots_phase, tab.a, tab.c, tab.m, tab.e, tab.alpha, tab.gamma_i, tab.new_f, tab.gamma,
            tab.error_order, self._scale, self.fs_hz, k0 + n_samples, out, kp_t, kp_z, self._stats)
        wall = time.perf_counter() - wall0
        status = int(self._ist[kn.IS_STATUS])
        if status != kn.STATUS_OK:
            reason = {kn.STATUS_NONFINITE: "non-finite state (NaN/inf)",
                      kn.STATUS_ECCENTRICITY: f"journal eccentricity ratio beyond solver.divergence_eps = "
                                              f"{self._fp[kn.FP_DIVERGENCE_EPS]:g}",
                      kn.STATUS_STEP_TOO_SMALL: "step size fell below 1e-10 s"}[status]
            state = self._zp if not np.all(np.isfinite(self._z)) else self._z
            raise DivergenceError(self._ts[kn.TS_T], state, reason)
        self.stats.steps += int(self._ist[kn.IS_STEPS]) - steps0
        self.stats.rejected += int(self._ist[kn.IS_REJECTED]) - rej0
        self.stats.rhs_evaluations += int(self._ist[kn.IS_FEVALS]) - fev0
        self.stats.wall_s += wall
        self.stats.simulated_s += n_samples / self.fs_hz
        t = np.arange(k0, k0 + got) / self.fs_hz
        return Chunk(
            t_s=t, q=out[:got, :n], v=out[:got, n:], fs_hz=self.fs_hz,
            keyphasor_t_s=kp_t[:got_kp].copy(), keyphasor_q=kp_z[:got_kp, :n].copy(),
            keyphasor_v=kp_z[:got_kp, n:].copy(), speed_rad_s=p.omega(t), phase_rad=p.phase(t),
        )

    # -- state -----------------------------------------------------------------------------------------
    def snapshot(self) -> SimState:
        """A copy of the full integrator state."""
        return SimState(self.t_s, self._z.copy(), self._fz.copy(), self._zp.copy(), self._fzp.copy(),
                        self._ts.copy(), self._ist.copy(), float(self._stats[0]))

    def restore(self, state: SimState) -> None:
        """Resume from a `snapshot` (same model and profile)."""
        self._z[:] = state.z
        self._fz[:] = state.fz
        self._zp[:] = state.z_prev
        self._fzp[:] = state.fz_prev
        self._ts[:] = state.ts
        self._ist[:] = state.ist
        self._stats[0] = state.max_eccentricity_ratio

    # -- outputs ---------------------------------------------------------------------------------------
    def node_xy(self, chunk: Chunk, node: int) -> tuple[np.ndarray, np.ndarray]:
        """Physical x, y (m) of 1-based ``node`` at the chunk's samples."""
        red = self.reduced
        return chunk.q @ red.physical(node, X), chunk.q @ red.physical(node, Y)
