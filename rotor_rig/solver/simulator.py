"""`Simulator`: advances the reduced rotor model chunk by chunk and returns resampled output.

The integrator (`rotor_rig.solver.kernel.advance`) takes adaptive Rosenbrock steps whose sizes never depend
on where a chunk ends; output samples lie on the absolute grid k / fs and come from the cubic Hermite
interpolant between steps (MODEL.md §11.3). Hence one 1-s chunk and a hundred 10-ms chunks give the same
samples, and the state can be snapshotted and restored exactly.
"""

from __future__ import annotations

import bisect
import math
import time
from dataclasses import dataclass

import numpy as np

from ..config import PROBE_RATE_RANGE_HZ
from ..errors import ConfigError, DivergenceError
from ..fe.assembly import X, Y, dof
from ..forces.parameters import ForceParameters
from ..linear import solve_with_prescribed, static_deflection
from ..reduced_model import ReducedModel, crack_bending_block, rub_torque_input
from ..speed import RPM, SpeedProfile
from . import kernel as kn
from .tableaus import TABLEAUS

# Step-collapse check (a model too stiff to integrate, e.g. a rub contact far too stiff for its clearance,
# which would crawl for hours with no output): over every COLLAPSE_WINDOW steps the mean step must be at
# least min(H_MEAN_MIN_S, T_rev / COLLAPSE_STEPS_PER_REV). Valid runs step 1e-5 s or more (rtol 1e-6
# included) and at most about 1000 times per revolution. A mean, so that the few tiny steps the controller
# takes after landing on a speed-profile knot never trip it. It runs here, between kernel calls of at most
# COLLAPSE_PIECE_S each, not in the kernel: any code added to the kernel's loop changes how LLVM compiles
# its fast-math arithmetic, and valid runs would no longer be bit-identical to earlier versions.
H_MEAN_MIN_S = 1e-6
COLLAPSE_STEPS_PER_REV = 20000.0
COLLAPSE_WINDOW = 1000
COLLAPSE_PIECE_S = 0.01
STATUS_STEP_COLLAPSED = 100  # set in counters[IS_STATUS] by the Simulator, never by the kernel


def _first_sample(entry: tuple) -> int:
    """The first sample of a parameter-log entry (its key for bisection)."""
    return entry[0]


@dataclass(frozen=True)
class SimState:
    """Complete integrator state (copies); `Simulator.restore` resumes from it bit for bit.

    Attributes
    ----------
    t_s : float
        Time of the next output sample (s).
    z, fz : numpy.ndarray
        Lateral state [q, v] and its time derivative at the integrator's time; ``z_prev``, ``fz_prev`` the
        same at the previous step (the ends of the Hermite interpolant).
    torsion : numpy.ndarray
        (6, n_torsion) modal torsion state: θ, θ̇, θ̈ now and at the previous step.
    step_control : numpy.ndarray
        Floats indexed by ``kernel.TS_*``: integrator time, previous step time, next step size, last error.
    counters : numpy.ndarray
        Integers indexed by ``kernel.IS_*``: next sample index, steps, rejections, next revolution, status,
        right-hand-side evaluations.
    stats : numpy.ndarray
        [max journal eccentricity ratio so far, rub torque at the integrator's time].
    parameters : ForceParameters
        The force parameters in force (changes still scheduled are not part of the state).
    """

    t_s: float
    z: np.ndarray
    fz: np.ndarray
    z_prev: np.ndarray
    fz_prev: np.ndarray
    torsion: np.ndarray
    step_control: np.ndarray
    counters: np.ndarray
    stats: np.ndarray
    parameters: ForceParameters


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
        Output sample rate [Hz], > 0 and at most the top of ``config.PROBE_RATE_RANGE_HZ`` (default
        ``solver.probe_rate_hz``).
    rtol : float, optional
        Relative tolerance (default ``solver.rtol``).
    method : str, optional
        ``"rodas4"`` or ``"rodas3"`` (default ``solver.method``).
    steps_per_rev_min : float, optional
        The step never exceeds T_rev / steps_per_rev_min (default ``solver.steps_per_rev_min``).
    params : ForceParameters, optional
        Bearing, rub and unbalance parameters (default: those of the model's config). They are not part of
        the reduced model, so one model serves runs with different parameters; `set_parameters` changes
        them during a run.
    """

    def __init__(self, reduced: ReducedModel, profile: SpeedProfile, *, fs_hz: float | None = None,
                 rtol: float | None = None, method: str | None = None,
                 steps_per_rev_min: float | None = None, params: ForceParameters | None = None) -> None:
        cfg = reduced.model.config
        sc = cfg.solver
        self.reduced = reduced
        params = ForceParameters.from_config(cfg) if params is None else params
        self._check_nodes(params)
        self._params = params
        self.fs_hz = float(sc.probe_rate_hz if fs_hz is None else fs_hz)
        # Only the top of solver.probe_rate_hz's range (memory): sweeps sample 64 times per revolution,
        # below 100 Hz for a slow run on linear bearings.
        hi = PROBE_RATE_RANGE_HZ[1]
        if not (np.isfinite(self.fs_hz) and 0 < self.fs_hz <= hi):
            raise ConfigError("fs_hz", fs_hz, f"a finite sample rate in (0, {hi:g}] (Hz)")
        self.rtol = float(sc.rtol if rtol is None else rtol)
        self._tab = TABLEAUS[sc.method if method is None else method]
        self._profile = profile
        start_rpm = float(profile.knots_omega[0] / RPM)
        if params.bearing.model == "capone" and start_rpm < sc.min_speed_rpm:
            raise ConfigError("speed", start_rpm, "the oil film needs a start speed >= solver.min_speed_rpm"
                                                  f" = {sc.min_speed_rpm:g} rpm")
        # Compared with a relative margin: rpm → rad/s → rpm does not round-trip exactly.
        if profile.max_rpm() > sc.max_speed_rpm * (1 + 1e-12):
            raise ConfigError("speed", profile.max_rpm(),
                              f"at most solver.max_speed_rpm = {sc.max_speed_rpm:g} rpm")
        self._steps_per_rev_min = float(sc.steps_per_rev_min if steps_per_rev_min is None
                                        else steps_per_rev_min)
        self._pack_structure(reduced)
        self._kernel_params, self._unbalance_input = self._pack_forces(params)
        self._scale = self._error_scale(reduced, params)
        self._pending: list[tuple[int, ForceParameters]] = []  # (sample index k, params from t = k / fs)
        nl = self._nl
        z0 = np.zeros(2 * nl)
        z0[:nl] = self.static_reduced_state(start_rpm)[:nl]
        self._z = z0
        self._fz = np.empty(2 * nl)
        self._stats = np.zeros(2)
        self._stats[1] = self._eval_rhs(profile.knots_t[0], self._z, self._fz)
        nt = reduced.n - nl
        self._tors = np.zeros((6, nt))  # starts untwisted: θ = θ̇ = 0, θ̈ from the initial rub torque
        self._tors[2] = self._torsion_rub_input * self._stats[1]
        self._tors[5] = self._tors[2]
        self._zp = self._z.copy()
        self._fzp = self._fz.copy()
        self._step_control = np.zeros(kn.TS_SIZE)
        self._step_control[kn.TS_T] = self._step_control[kn.TS_TPREV] = profile.knots_t[0]
        self._step_control[kn.TS_H] = 2 * np.pi / max(profile.knots_omega[0], 1.0) / 256
        self._step_control[kn.TS_ERR_OLD] = 1.0
        self._counters = np.zeros(kn.IS_SIZE, dtype=np.int64)
        self._counters[kn.IS_NEXT_SAMPLE] = int(np.ceil(profile.knots_t[0] * self.fs_hz - 1e-9))
        self._k_first = int(self._counters[kn.IS_NEXT_SAMPLE])
        self._log_start(self._k_first)
        self._window = (float(self._step_control[kn.TS_T]), 0)  # start of the collapse-check window
        self._collapse = ""
        self._counters[kn.IS_NEXT_REV] = int(np.floor(profile.knots_phase[0] / (2 * np.pi))) + 1
        self.stats = SolverStats()

    # -- set-up --------------------------------------------------------------------------------------
    def _check_nodes(self, params: ForceParameters) -> None:
        """The attachment nodes are structure (the reduced basis keeps them physical): they cannot change."""
        model = self.reduced.model
        if tuple(params.bearing.nodes) != tuple(model.bearing_nodes) or params.rub.node != model.rub_node:
            raise ValueError(f"force parameters for bearing nodes {tuple(params.bearing.nodes)} and rub node "
                             f"{params.rub.node}, but the model was reduced for {tuple(model.bearing_nodes)} "
                             f"and {model.rub_node}: the nodes are part of the model")

    def _pack_structure(self, red: ReducedModel) -> None:
        """The reduced model's arrays as the kernel takes them (premultiplied by the lateral M⁻¹)."""
        nl = red.n_lateral
        lat = slice(0, nl)
        tor = slice(nl, red.n)
        # The lateral block is what the Rosenbrock kernel integrates; torsion is one-way coupled (MODEL.md
        # §6.4) and advanced mode by mode (M_tt = I for mass-normalised modes).
        Minv = np.linalg.inv(red.M[lat, lat])
        self._minv = Minv
        self._minv_k = np.ascontiguousarray(Minv @ red.K[lat, lat])
        self._minv_c = np.ascontiguousarray(Minv @ red.C[lat, lat])
        self._minv_g = np.ascontiguousarray(Minv @ red.G[lat, lat])
        self._nl = nl
        bidx = np.asarray(red.bidx, dtype=np.int64)
        B = np.zeros((nl, kn.N_FORCES))
        for j in range(kn.N_FORCES):
            if bidx[j] >= 0:  # a rigid stator has no coordinates (-1)
                B[bidx[j], j] = 1.0  # a rub node that is also a bearing node adds onto the same coordinate
        self._minv_force_input = np.ascontiguousarray(Minv @ B)
        self._bidx = bidx
        # The crack's force acts on its element's 8 boundary coordinates (MODEL.md §16.6).
        cidx = np.asarray(red.crack_index, dtype=np.int64)
        Bc = np.zeros((nl, 8))
        for j, c in enumerate(cidx):
            Bc[c, j] = 1.0
        # Writable copies: numba compiles a read-only array as another type (a second compilation).
        self._crack_index = np.array(cidx if len(cidx) else np.zeros(8), dtype=np.int64)
        self._crack_input = np.ascontiguousarray(Minv @ Bc)
        self._crack_bending = crack_bending_block(red.crack_stiffness)
        self._gravity_accel = Minv @ red.f_gravity[lat]
        self._torsion_w2 = np.ascontiguousarray(np.diag(red.K[tor, tor]))
        self._torsion_c = np.ascontiguousarray(np.diag(red.C[tor, tor]))
        self._torsion_rub_input = np.ascontiguousarray(rub_torque_input(red)[tor])

    def _pack_forces(self, params: ForceParameters) -> tuple[np.ndarray, np.ndarray]:
        """The kernel's parameter vector (layout ``kernel.FP_*``) and unbalance input [Pc, Ps] of ``params``
        (force laws plus the solver settings that share the vector)."""
        red = self.reduced
        b, r = params.bearing, params.rub
        lat = slice(0, self._nl)
        Minv = self._minv
        # Pc, Ps: the unbalance of all disks combined, so the kernel needs one sin/cos of φ per call.
        P = np.zeros((self._nl, 2))
        for u in params.unbalances:
            ux, uy = Minv @ red.physical(u.node, X)[lat], Minv @ red.physical(u.node, Y)[lat]
            cb, sb = np.cos(u.phase_rad), np.sin(u.phase_rad)
            P[:, 0] += u.moment * (cb * ux + sb * uy)
            P[:, 1] += u.moment * (-sb * ux + cb * uy)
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
        fp[kn.FP_RUB_R2] = params.rub_radius_m
        fp[kn.FP_RAMP_TERM] = 1.0 if params.ramp_term else 0.0
        cfg = red.model.config
        fp[kn.FP_STATOR_X0], fp[kn.FP_STATOR_Y0] = params.stator_offset_m
        fp[kn.FP_STATOR_FLEX] = 1.0 if red.has_flexible_stator else 0.0
        fp[kn.FP_STATOR_K] = cfg.stator.stiffness
        for j, (px, py) in enumerate(params.preloads_n):
            fp[kn.FP_PRELOAD + 2 * j], fp[kn.FP_PRELOAD + 2 * j + 1] = px, py
        fp[kn.FP_CRACK_ON] = 1.0 if red.has_crack else 0.0
        fp[kn.FP_CRACK_LOSS] = params.crack_loss
        kn.set_crack_angles(fp, np.deg2rad(cfg.crack.angle_deg), red.crack_open_angle_rad)
        fp[kn.FP_RTOL] = self.rtol
        fp[kn.FP_STEPS_PER_REV] = self._steps_per_rev_min
        fp[kn.FP_DIVERGENCE_EPS] = red.model.config.solver.divergence_eps
        fp[kn.FP_H_MIN] = 1e-10
        return fp, P

    def _error_scale(self, red: ReducedModel, params: ForceParameters) -> np.ndarray:
        """Each lateral state component's typical amplitude, so the tolerance is relative to the motion it
        can have rather than to its (often near-zero) current value. Boundary coordinates: the bearing
        clearance; modes: the amplitude that moves some node by one clearance; velocities: that times Ω."""
        nl = self._nl
        clearance = params.bearing.clearance
        T = red.T
        trans = red.model.lateral[np.isin(red.model.lateral % 5, (X, Y))]
        w_ref = max(float(self._profile.knots_omega.max()), 100.0)
        scale = np.empty(2 * nl)
        physical = set(red.bidx[red.bidx >= 0].tolist())  # bearings, rub node, a flexible stator
        for k in range(nl):
            typ = clearance if k in physical else clearance / max(np.abs(T[trans, k]).max(), 1e-12)
            scale[k] = typ
            scale[nl + k] = typ * w_ref
        return scale

    def static_reduced_state(self, speed_rpm: float) -> np.ndarray:
        """Reduced coordinates of the static equilibrium at ``speed_rpm`` (journals as in MODEL.md §9.4)."""
        red = self.reduced
        model = red.model
        bearing = self._params.bearing
        q_full = static_deflection(model, speed_rpm, bearing=bearing, preloads=self._params.preloads_n)
        if bearing.model == "linear":
            n_lat = red.n_lateral
            Kb = np.zeros((red.n, red.n))
            for j in range(4):
                Kb[red.bidx[j], red.bidx[j]] = bearing.linear_stiffness
            f = red.f_gravity[:n_lat].copy()
            for j, (px, py) in enumerate(self._params.preloads_n):
                f[red.bidx[2 * j]] += px
                f[red.bidx[2 * j + 1]] += py
            eta = np.zeros(red.n)
            eta[:n_lat] = np.linalg.solve((red.K + Kb)[:n_lat, :n_lat], f)
            return self._stator_at_rest(eta)
        # Prescribe the journal coordinates, solve the reduced statics for the rest. Exact at the boundary
        # DOFs; at interior nodes the 2-kHz basis misses ~1e-3 of the gravity sag (tests/validation).
        journal_dofs = [(nd, k) for nd in model.bearing_nodes for k in (X, Y)]
        prescribed = {int(red.bidx[j]): float(q_full[dof(nd, k)]) for j, (nd, k) in enumerate(journal_dofs)}
        eta = np.zeros(red.n)
        n_lat = red.n_lateral
        eta[:n_lat] = solve_with_prescribed(red.K[:n_lat, :n_lat], red.f_gravity[:n_lat], prescribed)
        return self._stator_at_rest(eta)

    def _stator_at_rest(self, eta: np.ndarray) -> np.ndarray:
        """A flexible stator starts at its rest position (the shaft's statics leave it unloaded: the
        stator block of K carries no force)."""
        if self.reduced.has_flexible_stator:
            sx, sy = self.reduced.bidx[6], self.reduced.bidx[7]
            eta[sx], eta[sy] = self._params.stator_offset_m
        return eta

    def _eval_rhs(self, t: float, z: np.ndarray, dz: np.ndarray) -> float:
        """Lateral dz/dt at (t, z) into dz; returns the rub torque."""
        p = self._profile
        omega = float(p.omega(t))
        AB = np.empty((self._nl, 2 * self._nl))
        kn.linear_matrix(self._minv_k, self._minv_c, self._minv_g, omega, AB)
        return self._rhs(t, z, dz, AB, omega)

    def _rhs(self, t: float, z: np.ndarray, dz: np.ndarray, AB: np.ndarray, om_ref: float) -> float:
        """`kernel.rhs` on this simulator's arrays (the parameters in force, the current profile)."""
        p = self._profile
        return kn.rhs(t, z, dz, AB, om_ref, self._minv_g, self._minv_force_input, self._gravity_accel,
                      self._unbalance_input, self._bidx, self._kernel_params, p.knots_t, p.knots_omega,
                      p.knots_phase, np.empty(kn.N_FORCES), np.empty(kn.N_FORCES), np.empty(kn.N_FORCES),
                      self._crack_index, self._crack_bending, self._crack_input)

    # -- stepping --------------------------------------------------------------------------------------
    @property
    def t_s(self) -> float:
        """Time of the next output sample (s): where the next chunk starts."""
        return self._counters[kn.IS_NEXT_SAMPLE] / self.fs_hz

    @property
    def profile(self) -> SpeedProfile:
        return self._profile

    @property
    def integrator_t_s(self) -> float:
        """Time the integrator has reached (s): at or up to one step past the last output sample."""
        return float(self._step_control[kn.TS_T])

    @property
    def earliest_change_s(self) -> float:
        """The earliest time from which a new profile (`update_profile`) may change the speed and the run
        stay bit-identical to one that had the new profile from the start: the first output sample instant
        after the integrator's time. A knot exactly at the integrator's time would differ in the step before
        it (see `update_profile`)."""
        return self._first_sample_after(self.integrator_t_s) / self.fs_hz

    def _first_sample_after(self, t_s: float) -> int:
        """Index of the first output sample strictly after ``t_s``."""
        k = math.floor(t_s * self.fs_hz) + 1
        while k / self.fs_hz <= t_s:  # rounding of t_s * fs
            k += 1
        return k

    @property
    def phase_rad(self) -> float:
        """Shaft phase φ at the time of the next output sample (rad)."""
        return float(self._profile.phase(self.t_s))

    @property
    def error_scale(self) -> np.ndarray:
        """Typical amplitude of each lateral state component (the error-control scale), a copy."""
        return self._scale.copy()

    @property
    def parameters(self) -> ForceParameters:
        """The force parameters in force at the integrator's time."""
        return self._params

    @property
    def max_eccentricity_ratio(self) -> float:
        """Largest journal eccentricity ratio seen at a step so far."""
        return float(self._stats[0])

    def advance(self, duration_s: float) -> Chunk:
        """Integrate one chunk of ``duration_s`` (rounded to whole samples) and return its output.

        Raises
        ------
        DivergenceError
            If the state becomes non-finite, a journal leaves ``solver.divergence_eps`` × clearance, or the
            step size collapses (a mean step below ``H_MEAN_MIN_S`` and below T_rev /
            ``COLLAPSE_STEPS_PER_REV`` over ``COLLAPSE_WINDOW`` steps).
        """
        return self.advance_samples(self._samples_in(duration_s))

    def skip(self, duration_s: float) -> None:
        """Integrate ``duration_s`` (rounded to whole samples) as `advance` does, keeping no samples: a
        transient to discard costs no output memory (`skip_samples`)."""
        self.skip_samples(self._samples_in(duration_s))

    def _samples_in(self, duration_s: float) -> int:
        n_samples = int(round(duration_s * self.fs_hz)) if np.isfinite(duration_s) else -1
        if n_samples < 0:
            raise ConfigError("duration_s", duration_s, "a finite number >= 0 (s)")
        return n_samples

    def advance_samples(self, n_samples: int) -> Chunk:
        """Integrate until ``n_samples`` more output samples exist; see `advance`."""
        n = self.reduced.n
        k0 = int(self._counters[kn.IS_NEXT_SAMPLE])
        out = np.empty((n_samples, 2 * n))
        kp_t, kp_z = self._keyphasor_buffers(k0 + n_samples)
        got, got_kp = self._integrate(k0 + n_samples, out, kp_t, kp_z, keep=True)
        p = self._profile
        t = np.arange(k0, k0 + got) / self.fs_hz
        return Chunk(
            t_s=t, q=out[:got, :n], v=out[:got, n:], fs_hz=self.fs_hz,
            keyphasor_t_s=kp_t[:got_kp].copy(), keyphasor_q=kp_z[:got_kp, :n].copy(),
            keyphasor_v=kp_z[:got_kp, n:].copy(), speed_rad_s=p.omega(t), phase_rad=p.phase(t),
        )

    def skip_samples(self, n_samples: int) -> None:
        """Integrate as `advance_samples` does, keeping none of the samples (a transient to discard).

        The same steps and the same state afterwards; every kernel call writes its samples over the last
        call's in one small buffer, so a long transient costs no output memory.
        """
        n = self.reduced.n
        k0 = int(self._counters[kn.IS_NEXT_SAMPLE])
        piece = self._samples_per_call()
        kp_t, kp_z = self._keyphasor_buffers(min(k0 + n_samples, k0 + piece))
        self._integrate(k0 + n_samples, np.empty((min(n_samples, piece), 2 * n)), kp_t, kp_z, keep=False)

    def _samples_per_call(self) -> int:
        """Samples of one kernel call at most (COLLAPSE_PIECE_S)."""
        return max(1, int(round(COLLAPSE_PIECE_S * self.fs_hz)))

    def _keyphasor_buffers(self, k_end: int) -> tuple[np.ndarray, np.ndarray]:
        """Room for every keyphasor instant up to sample ``k_end`` (exclusive), with a margin."""
        t_end = k_end / self.fs_hz
        p = self._profile
        revs = (p.phase(t_end + 0.05) - p.phase(self._step_control[kn.TS_TPREV])) / (2 * np.pi)
        n_kp = int(revs) + 8
        return np.empty(n_kp), np.empty((n_kp, 2 * self.reduced.n))

    def _integrate(self, k_end: int, out: np.ndarray, kp_t: np.ndarray, kp_z: np.ndarray, *, keep: bool
                   ) -> tuple[int, int]:
        """Kernel calls until sample ``k_end``: into consecutive rows of ``out``, ``kp_t``, ``kp_z``
        (``keep``), or each call over the previous one's (then each buffer must hold one call's rows)."""
        p = self._profile
        tab = self._tab
        steps0, fev0 = int(self._counters[kn.IS_STEPS]), int(self._counters[kn.IS_FEVALS])
        rej0 = int(self._counters[kn.IS_REJECTED])
        wall0 = time.perf_counter()
        # Kernel calls of at most COLLAPSE_PIECE_S, writing into consecutive rows of the same buffers: the
        # steps do not depend on where a call ends, so the samples are those of one call.
        piece = self._samples_per_call()
        k0 = int(self._counters[kn.IS_NEXT_SAMPLE])
        got = got_kp = 0
        while self._counters[kn.IS_STATUS] == kn.STATUS_OK:
            self._apply_due_parameters()
            end = min(k_end, int(self._counters[kn.IS_NEXT_SAMPLE]) + piece)
            if self._pending:
                # Return right after the step that covers the change instant's sample (the first step
                # ending at or after it): the change acts from that step's end.
                end = min(end, self._pending[0][0] + 1)
            g, g_kp = kn.advance(
                self._z, self._fz, self._zp, self._fzp, self._tors, self._step_control, self._counters,
                self._minv_k, self._minv_c, self._minv_g, self._minv_force_input, self._gravity_accel,
                self._unbalance_input, self._bidx, self._kernel_params, self._crack_index,
                self._crack_bending, self._crack_input, self._torsion_w2, self._torsion_c,
                self._torsion_rub_input, p.knots_t, p.knots_omega, p.knots_phase, tab.a,
                tab.c, tab.m, tab.e, tab.alpha, tab.gamma_i, tab.new_f, tab.gamma, tab.error_order,
                self._scale, self.fs_hz, end, out[got:], kp_t[got_kp:], kp_z[got_kp:], self._stats)
            if keep:
                got += g
                got_kp += g_kp
            if self._counters[kn.IS_STATUS] == kn.STATUS_OK:
                self._check_collapse()
                self._apply_due_parameters()
            if self._counters[kn.IS_NEXT_SAMPLE] >= k_end:
                break
        wall = time.perf_counter() - wall0
        status = int(self._counters[kn.IS_STATUS])
        if status != kn.STATUS_OK:
            reason = {kn.STATUS_NONFINITE: "non-finite state (NaN/inf)",
                      kn.STATUS_ECCENTRICITY: f"journal eccentricity ratio beyond solver.divergence_eps = "
                                              f"{self._kernel_params[kn.FP_DIVERGENCE_EPS]:g}",
                      kn.STATUS_STEP_TOO_SMALL: "step size fell below 1e-10 s",
                      STATUS_STEP_COLLAPSED: self._collapse}[status]
            state = self._zp if not np.all(np.isfinite(self._z)) else self._z
            raise DivergenceError(self._step_control[kn.TS_T], state, reason)
        self.stats.steps += int(self._counters[kn.IS_STEPS]) - steps0
        self.stats.rejected += int(self._counters[kn.IS_REJECTED]) - rej0
        self.stats.rhs_evaluations += int(self._counters[kn.IS_FEVALS]) - fev0
        self.stats.wall_s += wall
        self.stats.simulated_s += (k_end - k0) / self.fs_hz
        return got, got_kp

    def _check_collapse(self) -> None:
        """Close the collapse-check window once it holds COLLAPSE_WINDOW steps; mark a collapse in the
        status (so that, like a divergence, every later call raises until a `restore`)."""
        t, steps = float(self._step_control[kn.TS_T]), int(self._counters[kn.IS_STEPS])
        t0, steps0 = self._window
        if steps - steps0 < COLLAPSE_WINDOW:
            return
        h = (t - t0) / (steps - steps0)
        t_rev = 2 * np.pi / max(float(self._profile.omega(t)), 1.0)
        if h < min(H_MEAN_MIN_S, t_rev / COLLAPSE_STEPS_PER_REV):
            self._collapse = (f"the step size collapsed: a mean step of {h:.3g} s over the last "
                              f"{steps - steps0} steps, {t_rev / h:.3g} steps per revolution (valid runs "
                              "take at most about 1000); the model is too stiff to integrate, e.g. "
                              "rub.stiffness for the rub.clearance")
            self._counters[kn.IS_STATUS] = STATUS_STEP_COLLAPSED
        self._window = (t, steps)

    def set_parameters(self, params: ForceParameters, *, at_s: float | None = None) -> None:
        """Change the force parameters (bearing, rub, unbalance) from time ``at_s`` on; the model is kept.

        ``at_s`` is rounded to the nearest output sample instant T and must lie after the integrator's time
        (at or after `earliest_change_s`, its default). The new parameters act from the end of the first
        integrator step that reaches T (at most one step, T_rev / steps_per_rev_min, after it; samples up
        to there come from the old laws). Steps do not depend on where chunks end, so a change scheduled
        before a run and the same change requested live (before the integrator reaches T) give
        bit-identical runs. The kernel is not touched: a stop inside it would change its fast-math code.
        Changes are applied in time order; a later call for the same instant replaces the earlier one. The
        error scale stays the one set at construction (from the first parameters' bearing clearance).

        Raises
        ------
        ValueError
            If ``at_s`` is not after the integrator's time, or ``params`` has other bearing or rub nodes.
        """
        self._check_nodes(params)
        t_int = self.integrator_t_s
        at = self.earliest_change_s if at_s is None else float(at_s)
        k = round(at * self.fs_hz) if np.isfinite(at) else 0
        if not np.isfinite(at) or k / self.fs_hz <= t_int:
            raise ValueError(f"a parameter change at t = {at_s} s, but the integrator is at {t_int:.9f} s: "
                             f"the earliest is {self.earliest_change_s:.9f} s")
        # In time order, one change per instant (a ramp schedules a thousand: no sort of the whole list).
        i = bisect.bisect_left(self._pending, k, key=lambda c: c[0])
        if i < len(self._pending) and self._pending[i][0] == k:
            self._pending[i] = (k, params)
        else:
            self._pending.insert(i, (k, params))

    def clear_parameter_changes(self, from_s: float) -> None:
        """Drop the scheduled parameter changes at or after ``from_s`` (rounded to a sample instant, as
        `set_parameters` rounds), e.g. before re-applying a fault schedule that gained an entry there."""
        k = round(from_s * self.fs_hz)
        self._pending = [c for c in self._pending if c[0] < k]

    def _apply_due_parameters(self) -> None:
        """Swap in a pending change once its instant's sample is out, i.e. the integrator has reached the
        instant (between kernel calls, at the end of that step)."""
        while self._pending and self._counters[kn.IS_NEXT_SAMPLE] > self._pending[0][0]:
            _, params = self._pending.pop(0)
            self._params = params
            self._kernel_params, self._unbalance_input = self._pack_forces(params)
            self._log_parameters(self._first_sample_after(self.integrator_t_s))
            # The next step starts from the derivative under the new laws (its first stage, the torsion's
            # starting torque), evaluated as the kernel evaluates a step's end (the matrix at the step's
            # start speed).
            self._restart_derivative()

    def _log_start(self, k: int) -> None:
        """Start the log of the parameters in force: the present ones from sample ``k`` (and before)."""
        self._params_log: list[tuple[int, ForceParameters, np.ndarray]] = []
        self._log_parameters(k)

    def _log_parameters(self, k: int) -> None:
        """The present parameters (and their packed kernel vector) are in force from sample ``k`` on."""
        self._params_log.append((k, self._params, self._kernel_params))

    def _restart_derivative(self) -> None:
        """Recompute the derivative and rub torque at the integrator's time, as at the end of a step."""
        old = self._profile
        om_ref = float(kn.speed_at(self._step_control[kn.TS_TPREV], old.knots_t, old.knots_omega,
                                   old.knots_phase)[0])
        AB = np.empty((self._nl, 2 * self._nl))
        kn.linear_matrix(self._minv_k, self._minv_c, self._minv_g, om_ref, AB)
        self._stats[1] = self._rhs(float(self._step_control[kn.TS_T]), self._z, self._fz, AB, om_ref)

    def update_profile(self, profile: SpeedProfile) -> None:
        """Replace the speed profile for the future (a live speed command); state and step size are kept.

        The integrator has already used the old profile up to its current step time ``t_int`` =
        `integrator_t_s`, which may lie up to one step (T_rev / steps_per_rev_min, about 0.4 ms
        at 6000 rpm) after the last output sample. The new profile therefore takes effect from ``t_int``, not
        from `t_s`: it must agree with the old one on ``[min(t_last, t_int), t_int]``, ``t_last`` the last
        output sample — the speed there (the samples still pending from the last step, and
        `set_lateral_state`, read the new profile), and the phase at ``t_int``. So a command must change the
        speed only at or after ``t_int``. Kernel steps never cross a knot, so a knot after ``t_int`` is
        honoured exactly and the run is bit-identical to one that had the new profile from the start. A knot
        exactly at ``t_int`` differs from such a run in the one step before it, at the size of the unbalance
        ramp term: a run that knows the knot evaluates that step's last stage with the new Ω̇. The error
        scale stays the one set at construction (from the first profile's top speed).

        Raises
        ------
        ValueError
            If the new profile's speed or phase differs from the old one on that interval.
        ConfigError
            If the new profile exceeds ``solver.max_speed_rpm``.
        """
        sc = self.reduced.model.config.solver
        if profile.max_rpm() > sc.max_speed_rpm * (1 + 1e-12):
            raise ConfigError("speed", profile.max_rpm(),
                              f"at most solver.max_speed_rpm = {sc.max_speed_rpm:g} rpm")
        old = self._profile
        t_int = float(self._step_control[kn.TS_T])
        k_last = max(int(self._counters[kn.IS_NEXT_SAMPLE]) - 1, self._k_first)
        t_lo = min(k_last / self.fs_hz, t_int)
        # Two piecewise-linear speeds agree on an interval iff they agree at its ends and at each knot inside.
        knots = np.concatenate([old.knots_t, profile.knots_t])
        t_check = np.unique(np.concatenate([[t_lo, t_int], knots[(knots > t_lo) & (knots < t_int)]]))
        w_old, w_new = old.omega(t_check), profile.omega(t_check)
        # Tolerances cover rounding only: rpm → rad/s conversions, a phase re-accumulated from other knots.
        w_tol = 1e-12 * max(float(old.knots_omega.max()), 1.0)
        bad = np.abs(w_new - w_old) > w_tol
        if np.any(bad):
            t_bad = float(t_check[np.argmax(bad)])
            raise ValueError(f"new profile changes the speed at t = {t_bad:.9f} s, before the integrator's "
                             f"time {t_int:.9f} s ({w_new[bad][0] / RPM:.6g} rpm instead of "
                             f"{w_old[bad][0] / RPM:.6g})")
        phi_old, phi_new = float(old.phase(t_int)), float(profile.phase(t_int))
        if abs(phi_new - phi_old) > 1e-12 * max(abs(phi_old), 1.0) + 1e-9:
            raise ValueError(f"new profile's phase at the integrator's time {t_int:.9f} s is "
                             f"{phi_new:.12g} rad, not {phi_old:.12g} rad (the phase must be continuous)")
        self._profile = profile
        # The derivative at t_int is the one after a knot there (Ω̇ may jump: the unbalance ramp term), as the
        # kernel evaluates it at the end of a step; it is the last step's Hermite end slope and the next
        # step's first stage. Evaluated as the kernel does (its speed_at, the matrix at the step's start
        # speed), so that a switch reproduces, bit for bit, a run that had the new profile from the start.
        om_ref = float(kn.speed_at(self._step_control[kn.TS_TPREV], old.knots_t, old.knots_omega,
                                   old.knots_phase)[0])
        AB = np.empty((self._nl, 2 * self._nl))
        kn.linear_matrix(self._minv_k, self._minv_c, self._minv_g, om_ref, AB)
        self._stats[1] = self._rhs(t_int, self._z, self._fz, AB, om_ref)

    # -- state -----------------------------------------------------------------------------------------
    def snapshot(self) -> SimState:
        """A copy of the full integrator state."""
        return SimState(self.t_s, self._z.copy(), self._fz.copy(), self._zp.copy(), self._fzp.copy(),
                        self._tors.copy(), self._step_control.copy(), self._counters.copy(),
                        self._stats.copy(), self._params)

    def restore(self, state: SimState) -> None:
        """Resume from a `snapshot` (same model and profile), with its force parameters; parameter changes
        still scheduled are dropped."""
        self._z[:] = state.z
        self._fz[:] = state.fz
        self._zp[:] = state.z_prev
        self._fzp[:] = state.fz_prev
        self._step_control[:] = state.step_control
        self._counters[:] = state.counters
        if state.parameters is not self._params:
            self._params = state.parameters
            self._kernel_params, self._unbalance_input = self._pack_forces(state.parameters)
        self._pending = []
        self._log_start(int(self._counters[kn.IS_NEXT_SAMPLE]))
        self._tors[:] = state.torsion
        self._stats[:] = state.stats
        self._window = (float(self._step_control[kn.TS_T]), int(self._counters[kn.IS_STEPS]))

    def set_lateral_state(self, q: np.ndarray, v: np.ndarray) -> None:
        """Replace the lateral reduced coordinates and velocities (an initial condition, a perturbation).

        Before the first output the state is set at the start time; afterwards at the time of the last
        output sample, so that ``advance_samples(n)`` then ends exactly n samples later (the integrator's own
        step may have run ahead of the output, and is discarded).
        """
        nl = self._nl
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        if q.shape != (nl,) or v.shape != (nl,):
            raise ValueError(f"lateral state must have {nl} coordinates and {nl} velocities")
        k_next = int(self._counters[kn.IS_NEXT_SAMPLE])
        if k_next > self._k_first:
            self._step_control[kn.TS_T] = (k_next - 1) / self.fs_hz
            # Keyphasor instants after the new time were possibly passed by the discarded step: recount.
            rev = np.floor(self._profile.phase(self._step_control[kn.TS_T]) / (2 * np.pi))
            self._counters[kn.IS_NEXT_REV] = int(rev) + 1
        self._z[:nl] = q
        self._z[nl:] = v
        self._stats[1] = self._eval_rhs(self._step_control[kn.TS_T], self._z, self._fz)
        self._zp[:] = self._z
        self._fzp[:] = self._fz
        self._step_control[kn.TS_TPREV] = self._step_control[kn.TS_T]

    # -- outputs ---------------------------------------------------------------------------------------
    def node_xy(self, chunk: Chunk, node: int) -> tuple[np.ndarray, np.ndarray]:
        """Physical x, y (m) of 1-based ``node`` at the chunk's samples."""
        red = self.reduced
        return chunk.q @ red.physical(node, X), chunk.q @ red.physical(node, Y)

    def nodes_xy(self, chunk: Chunk, nodes: list[int]) -> np.ndarray:
        """Physical x, y (m) of each 1-based node in ``nodes`` at the chunk's samples, shape (2 len(nodes),
        N): rows x, y of the first node, then of the next (one product for all, each row contiguous)."""
        red = self.reduced
        basis = np.stack([red.physical(node, k) for node in nodes for k in (X, Y)])
        return basis @ chunk.q.T

    def _parameter_spans(self, chunk: Chunk) -> list[tuple[slice, ForceParameters, np.ndarray]]:
        """The chunk's samples split by the parameters in force at each (a change at T acts at t >= T), with
        each span's packed kernel parameters."""
        k = np.rint(chunk.t_s * chunk.fs_hz)
        log = self._params_log
        if len(k) == 0:
            return [(slice(0, 0), self._params, self._kernel_params)]
        # Only the entries whose span can meet the chunk (a ramp leaves thousands in the log).
        first = max(0, bisect.bisect_right(log, k[0], key=_first_sample) - 1)
        last = bisect.bisect_right(log, k[-1], key=_first_sample)
        spans = []
        for i in range(first, last):
            k_from, params, fp = log[i]
            # The first entry also covers anything earlier (a chunk from before a `restore`).
            lo = 0 if i == 0 else int(np.searchsorted(k, k_from))
            k_to = log[i + 1][0] if i + 1 < len(log) else np.inf
            hi = int(np.searchsorted(k, k_to))
            if hi > lo:
                spans.append((slice(lo, hi), params, fp))
        return spans or [(slice(0, len(k)), self._params, self._kernel_params)]

    def eccentricity_ratios(self, chunk: Chunk) -> np.ndarray:
        """Journal eccentricity ratio e/C of each bearing at the samples, shape (N, 2)."""
        b = self._bidx
        clearance = np.empty(len(chunk.q))
        for span, params, _ in self._parameter_spans(chunk):
            clearance[span] = params.bearing.clearance
        return np.stack([np.hypot(chunk.q[:, b[0]], chunk.q[:, b[1]]),
                         np.hypot(chunk.q[:, b[2]], chunk.q[:, b[3]])], axis=1) / clearance[:, None]

    def stator_xy(self, chunk: Chunk) -> tuple[np.ndarray, np.ndarray]:
        """Stator centre x, y (m) at the chunk's samples: its coordinates if flexible, else the offset in
        force at each sample."""
        b = self._bidx
        if self.reduced.has_flexible_stator:
            return chunk.q[:, b[6]].copy(), chunk.q[:, b[7]].copy()
        x, y = np.empty(len(chunk.q)), np.empty(len(chunk.q))
        for span, params, _ in self._parameter_spans(chunk):
            x[span], y[span] = params.stator_offset_m
        return x, y

    def parameters_at_end(self, chunk: Chunk) -> ForceParameters:
        """The force parameters in force at the chunk's last sample (`parameters` is the integrator's, which
        may already hold a change that acts only from a later sample)."""
        return self._parameter_spans(chunk)[-1][1]

    def contact(self, chunk: Chunk) -> RubState:
        """Ground-truth rub state at the rub node for each sample (MODEL.md §8, §16.1), under the parameters
        in force at that sample."""
        b = self._bidx
        q, v = chunk.q, chunk.v
        pn, pen, mz = np.empty(len(q)), np.empty(len(q)), np.empty(len(q))
        sx, sy = self.stator_xy(chunk)
        if self.reduced.has_flexible_stator:
            svx, svy = v[:, b[6]].copy(), v[:, b[7]].copy()
        else:
            svx = svy = np.zeros(len(q))
        for span, _, fp in self._parameter_spans(chunk):
            kn.rub_series(q[span, b[4]].copy(), q[span, b[5]].copy(), v[span, b[4]].copy(),
                          v[span, b[5]].copy(), sx[span], sy[span], svx[span], svy[span],
                          chunk.speed_rad_s[span], fp, pn[span], pen[span], mz[span])
        return RubState(in_contact=pen > 0.0, normal_force_n=pn, penetration_m=pen, friction_torque_nm=mz)


@dataclass(frozen=True)
class RubState:
    """Rub contact per sample: contact flag, normal force (N), penetration (m), friction torque (N m)."""

    in_contact: np.ndarray
    normal_force_n: np.ndarray
    penetration_m: np.ndarray
    friction_torque_nm: np.ndarray
