"""Parameter sweeps for bifurcation diagrams (MODEL.md §12.1–§12.5).

For each value of the swept parameter the rotor runs ``transient_revs`` revolutions, then records
``recorded_revs`` revolutions: the Disk-2 Poincaré section at the keyphasor phase (φ = 2πk, exact instants
from the integrator), the order spectrum of Disk-2 x, the last revolutions of the orbit and the rub contact.
A value whose section is not periodic is recorded for ``chaos_revs`` revolutions in total, so the 0–1 test
and the Poincaré geometry see enough points, and gets a largest Lyapunov exponent of the revolution map
where that vote decides between quasi-periodic and chaotic.

Two ways to start each value (recorded in the output):

* ``continuation``: from the previous value's final state, swept upwards and/or downwards, which exposes
  hysteresis and jumps (the paper most likely did this);
* ``fixed``: every value from the static equilibrium.

One ``ReducedModel`` per process serves all values: a swept eccentricity, gap or stiffness is a force
parameter (`rotor_rig.sweep_kinds`), handed to each value's own `Simulator`, not a rebuilt model. Work is
split into independent tasks (one per continuation direction, or batches of fixed-start values) that run on
local processes or on a Dask distributed cluster with identical results (`rotor_rig.sweep_runner`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .classify import Classification, classify, largest_lyapunov
from .classify.decision import CHAOS_VOTES_NEEDED
from .config import RigConfig, config_to_dict
from .errors import ConfigError, DivergenceError
from .fe.assembly import X, Y
from .forces.parameters import ForceParameters
from .model import build_model
from .reduced_model import ReducedModel, reduce_model
from .signal.spectrum import order_spectrum
from .solver.simulator import Simulator
from .speed import RPM, SpeedProfile
from .sweep_kinds import SWEEP_KINDS

POINTS_PER_REV = 64
ORBIT_REVS = 20
MAX_ORDER = 5.0
# classify() tests periods up to n_max = 16 and needs 2·n_max Poincaré points.
MIN_RECORDED_REVS = 32


@dataclass(frozen=True)
class SweepSpec:
    """What to sweep and how.

    Attributes
    ----------
    kind : {"speed", "eccentricity", "gap", "stiffness"}
    values : tuple of float
        Parameter values in the sweep's unit (rpm, m, m, N/m^1.5), increasing.
    speed_rpm : float
        Run speed for the non-speed sweeps.
    transient_revs, recorded_revs : int
        Revolutions discarded, then recorded (Poincaré points, spectrum).
    chaos_revs : int
        Total recorded revolutions for a value that is not periodic after ``recorded_revs``.
    initial : {"continuation", "fixed"}
    directions : tuple of {"up", "down"}
        Continuation directions (``fixed`` runs once and reports direction "fixed").
    lyapunov : {"auto", "always", "never"}
        Largest Lyapunov exponent of the revolution map. ``auto``: only where its vote decides the class
        (a non-periodic value with exactly one chaos vote from the 0–1 test and the section geometry);
        ``always``: every value (for a λ1 column); ``never``.
    lyapunov_revs : int
        Revolution-map iterations for the exponent.
    rtol : float
        Integrator tolerance, tighter than the real-time default (1e-2): the period test's tolerance is
        1e-3 of the orbit (MODEL.md §12.5), and integrator noise scatters a period-1 section by 2–3e-3 of
        the orbit at rtol 1e-2 and still by ~2e-3 at some settings at 1e-3 (4000 rpm, e = 0.2 mm), where
        the 0–1 test and the section geometry then call it chaos; at 1e-4 it is clean.
    """

    kind: str
    values: tuple[float, ...]
    speed_rpm: float = 5200.0
    transient_revs: int = 150
    recorded_revs: int = 64
    chaos_revs: int = 256
    initial: str = "continuation"
    directions: tuple[str, ...] = ("up", "down")
    lyapunov: str = "auto"
    lyapunov_revs: int = 100
    rtol: float = 1e-4

    def __post_init__(self) -> None:
        if self.kind not in SWEEP_KINDS:
            raise ConfigError("sweep", self.kind, f"one of {', '.join(SWEEP_KINDS)}")
        v = np.asarray(self.values, dtype=float)
        if v.ndim != 1 or len(v) < 1 or not np.all(np.isfinite(v)):
            raise ConfigError("--start/--stop/--step", self.values, "at least one finite value")
        # Continuation "down" runs the values reversed; a shuffled list would make that meaningless.
        if np.any(np.diff(v) <= 0):
            raise ConfigError("--start/--stop/--step", self.values, "strictly increasing values")
        if SWEEP_KINDS[self.kind].is_speed and v[0] <= 0:
            raise ConfigError("--start", float(v[0]), "a speed > 0 (rpm)")
        if not (np.isfinite(self.speed_rpm) and self.speed_rpm > 0):
            raise ConfigError("--speed-rpm", self.speed_rpm, "a speed > 0 (rpm)")
        if self.initial not in ("continuation", "fixed"):
            raise ConfigError("--initial", self.initial, "continuation or fixed")
        if not self.directions:
            raise ConfigError("--direction", self.directions, "up, down or both")
        for d in self.directions:
            if d not in ("up", "down"):
                raise ConfigError("--direction", d, "up, down or both")
        if self.transient_revs < 0:
            raise ConfigError("--transient-revs", self.transient_revs, "an integer >= 0")
        if self.recorded_revs < MIN_RECORDED_REVS:
            raise ConfigError("--recorded-revs", self.recorded_revs,
                              f"an integer >= {MIN_RECORDED_REVS} (the period test up to period 16 needs two "
                              "periods of Poincaré points)")
        if self.chaos_revs < self.recorded_revs:
            raise ConfigError("--chaos-revs", self.chaos_revs, f"an integer >= --recorded-revs "
                                                               f"({self.recorded_revs})")
        if self.lyapunov not in ("auto", "always", "never"):
            raise ConfigError("--lyapunov", self.lyapunov, "auto, always or never")
        if self.lyapunov_revs < 1:
            raise ConfigError("lyapunov_revs", self.lyapunov_revs, "an integer >= 1")
        if not (0 < self.rtol <= 0.1):
            raise ConfigError("--rtol", self.rtol, "a number in (0, 0.1]")

    @staticmethod
    def from_range(kind: str, start: float, stop: float, step: float, **kw: object) -> SweepSpec:
        """Values start, start + step, … up to stop inclusive (to within step/1000)."""
        for name, v in (("--start", start), ("--stop", stop), ("--step", step)):
            if not np.isfinite(v):
                raise ConfigError(name, v, "a finite number")
        if step <= 0:
            raise ConfigError("--step", step, "a number > 0")
        if stop < start:
            raise ConfigError("--stop", stop, f"a number >= --start ({start:g})")
        n = int(np.floor((stop - start) / step + 1e-3)) + 1
        if n > 100_000:
            raise ConfigError("--step", step, "at most 100000 values per sweep")
        values = tuple(float(v) for v in start + step * np.arange(n))
        return SweepSpec(kind=kind, values=values, **kw)  # type: ignore[arg-type]


@dataclass
class PointResult:
    """Everything recorded for one parameter value in one direction."""

    value: float
    direction: str
    poincare: np.ndarray  # (N_P, 2) Disk-2 x, y at φ = 2πk (m)
    orders: np.ndarray
    amplitude: np.ndarray  # Disk-2 x order spectrum (m), orders <= MAX_ORDER
    orbit: np.ndarray  # (ORBIT_REVS·POINTS_PER_REV, 2) last revolutions of Disk 2 (m)
    classification: dict
    max_radius_m: float
    contact_fraction: float
    max_eccentricity_ratio: tuple[float, float]
    wall_s: float
    diverged: str | None = None


@dataclass
class SweepResult:
    """A whole sweep: the spec, the configuration and the per-value results in run order."""

    spec: SweepSpec
    config: dict
    points: list[PointResult]
    wall_s: float
    scheduler: str
    provenance: dict = field(default_factory=dict)

    def same_runs(self, other: SweepResult) -> bool:
        """Whether two sweeps hold bit-identical runs (values, directions, sections, spectra, orbits,
        radii, contact and classifications), as a local and a Dask run of the same sweep must."""
        return len(self.points) == len(other.points) and all(
            p.value == q.value and p.direction == q.direction and np.array_equal(p.poincare, q.poincare)
            and np.array_equal(p.amplitude, q.amplitude) and np.array_equal(p.orbit, q.orbit)
            and p.classification == q.classification
            and np.array_equal([p.max_radius_m, p.contact_fraction], [q.max_radius_m, q.contact_fraction],
                               equal_nan=True)
            for p, q in zip(self.points, other.points, strict=True))

    def summary(self) -> dict:
        """``{"values": N, "classes": {...}, "rub_values": n, "wall_s": t}`` (the CLI's ``--json``)."""
        classes: dict[str, int] = {}
        for p in self.points:
            m = p.classification["motion"]
            classes[m] = classes.get(m, 0) + 1
        return {
            "values": len(self.spec.values),
            "runs": len(self.points),
            "classes": classes,
            "rub_values": int(sum(p.classification["rub"] for p in self.points)),
            "diverged": int(sum(p.diverged is not None for p in self.points)),
            "wall_s": self.wall_s,
        }


# -- one value ----------------------------------------------------------------------------------------

def config_for(cfg: RigConfig, kind: str, value: float) -> RigConfig:
    """The configuration of one sweep value (the speed is not a config key: it is the run speed)."""
    return SWEEP_KINDS[kind].config_for(cfg, value)


def _rotor_map(sim: Simulator, rev_samples: int) -> tuple[Callable[[np.ndarray], np.ndarray], np.ndarray]:
    """The revolution (stroboscopic) map of the lateral state, in coordinates scaled to typical size."""
    nl = sim.reduced.n_lateral
    scale = sim.error_scale

    def step(x: np.ndarray) -> np.ndarray:
        z = x * scale
        sim.set_lateral_state(z[:nl], z[nl:])
        chunk = sim.advance_samples(rev_samples)
        return np.concatenate([chunk.q[-1, :nl], chunk.v[-1, :nl]]) / scale

    return step, scale


ContinuationStart = tuple[np.ndarray, float]  # lateral state z and phase φ mod 2π, handed to the next value


def run_value(cfg: RigConfig, spec: SweepSpec, value: float, direction: str,
              start: ContinuationStart | None = None, *, reduced: ReducedModel | None = None
              ) -> tuple[PointResult, ContinuationStart | None]:
    """Run one sweep value; return its result and the final (lateral state, phase) for continuation.

    ``start`` is the previous value's (lateral state z, phase φ mod 2π); ``None`` starts from the static
    equilibrium. A diverged value is reported (``diverged`` set, classification "diverged") and breaks the
    continuation chain: the next value restarts from its static equilibrium. ``reduced`` is the model
    every value runs on (default: this process's one for ``cfg``); the value sets a force parameter.
    """
    wall0 = time.perf_counter()
    kind = SWEEP_KINDS[spec.kind]
    vcfg = kind.config_for(cfg, value)
    params = ForceParameters.from_config(vcfg)
    speed_rpm = kind.run_speed_rpm(value, spec.speed_rpm)
    red = _reduced(cfg) if reduced is None else reduced
    f_rot = speed_rpm / 60.0
    phase0 = 0.0 if start is None else float(start[1])
    profile = SpeedProfile.from_knots([0.0], [speed_rpm * RPM], phase0=phase0)
    # Output exactly POINTS_PER_REV samples per revolution: the spectrum needs no resampling and the
    # revolution map is a whole number of samples.
    sim = Simulator(red, profile, fs_hz=POINTS_PER_REV * f_rot, rtol=spec.rtol, params=params)
    nl = red.n_lateral
    if start is not None:
        sim.set_lateral_state(start[0][:nl], start[0][nl:])
    rx, ry = red.physical(vcfg.rub.node, X)[:nl], red.physical(vcfg.rub.node, Y)[:nl]
    delta = vcfg.rub.clearance
    try:
        transient = sim.advance_samples(spec.transient_revs * POINTS_PER_REV)
        t0 = sim.t_s
        chunk = sim.advance_samples(spec.recorded_revs * POINTS_PER_REV)
        section = _Section(sim, t0, [transient, chunk])
        x, y = chunk.q[:, :nl] @ rx, chunk.q[:, :nl] @ ry
        pq = section.points(spec.recorded_revs)
        px, py = pq @ rx, pq @ ry
        contact = sim.contact(chunk).in_contact
        ecc = sim.eccentricity_ratios(chunk).max(axis=0)
        orders, amp = order_spectrum(x, chunk.phase_rad, POINTS_PER_REV)
        keep = orders <= MAX_ORDER + 1e-9
        extent = float(max(np.ptp(x), np.ptp(y)))
        # The rub flag compares the distance from the stator centre with δ (MODEL.md §16.1); the recorded
        # radius stays the one about the bearing axis (the critical-speed peak, the plots).
        r_rub = _stator_radius(sim, chunk, x, y)
        first = classify(np.column_stack([px, py]), series=px, contact_fraction=float(contact.mean()),
                         max_radius=r_rub, clearance=delta, orbit_extent=extent)
        r_max = float(np.hypot(x, y).max())
        contact_frac = float(contact.mean())
        last = chunk
        if first.period is None and spec.chaos_revs > spec.recorded_revs:
            more = last = sim.advance_samples((spec.chaos_revs - spec.recorded_revs) * POINTS_PER_REV)
            section.add(more)
            mx, my = more.q[:, :nl] @ rx, more.q[:, :nl] @ ry
            pq = section.points(spec.chaos_revs)
            px, py = pq @ rx, pq @ ry
            mc = sim.contact(more).in_contact
            n0, n1 = len(contact), len(mc)
            contact_frac = float((contact.sum() + mc.sum()) / (n0 + n1))
            r_max = max(r_max, float(np.hypot(mx, my).max()))
            r_rub = max(r_rub, _stator_radius(sim, more, mx, my))
            ecc = np.maximum(ecc, sim.eccentricity_ratios(more).max(axis=0))
            x, y = mx, my
        # Hand on the state at the last output sample, with its phase: the next value starts exactly there.
        end = (np.concatenate([last.q[-1, :nl], last.v[-1, :nl]]),
               float(np.mod(last.phase_rad[-1], 2 * np.pi)))
        section_xy = np.column_stack([px, py])
        evidence = dict(series=px, contact_fraction=contact_frac, max_radius=r_rub, clearance=delta,
                        orbit_extent=extent, spectrum=(orders[keep], amp[keep]))
        cls = classify(section_xy, **evidence)
        if spec.lyapunov == "always" or (spec.lyapunov == "auto" and _lyapunov_decides(cls)):
            try:
                lyap = _lyapunov(red, params, speed_rpm, end, spec.lyapunov_revs)
            except DivergenceError:
                # The tight-tolerance twin runs can fail where the sweep's own run did not; the exponent
                # then simply does not vote, rather than discarding a value that ran to the end.
                lyap = None
            if lyap is not None:
                cls = classify(section_xy, lyapunov=lyap, **evidence)
        orbit = np.column_stack([x, y])[-ORBIT_REVS * POINTS_PER_REV:]
        result = PointResult(value, direction, section_xy, orders[keep], amp[keep], orbit,
                             cls.to_dict(), r_max, contact_frac, (float(ecc[0]), float(ecc[1])),
                             time.perf_counter() - wall0)
        return result, end
    except DivergenceError as err:
        n_bins = int(MAX_ORDER * spec.recorded_revs) + 1
        cls = {"motion": "diverged", "period": None, "rub": False, "rub_kind": "none", "reason": str(err)}
        result = PointResult(value, direction, np.zeros((0, 2)), np.arange(n_bins) / spec.recorded_revs,
                             np.zeros(n_bins), np.zeros((0, 2)), cls, float("nan"), float("nan"),
                             (float("nan"), float("nan")), time.perf_counter() - wall0, diverged=str(err))
        return result, None


def _stator_radius(sim: Simulator, chunk, x: np.ndarray, y: np.ndarray) -> float:
    """Largest distance of Disk 2 (``x``, ``y`` at the chunk's samples) from the stator centre: the offset
    in force, or the moving centre of a flexible stator. For the centred rigid stator it is the radius
    about the bearing axis, bit for bit."""
    sx, sy = sim.stator_xy(chunk)
    return float(np.hypot(x - sx, y - sy).max())


class _Section:
    """Keyphasor (φ = 2πk) states pooled over chunks, picked by revolution number.

    The integrator reports a keyphasor instant in the call whose step crosses it, and its last step runs
    past the chunk's end: an instant at (or just after) a chunk boundary lands in the earlier chunk. So the
    instants of one chunk number N − 1, N or N + 1 for N revolutions. Pooling every chunk and selecting the
    revolutions k ≥ φ(t0)/2π gives exactly N consecutive points for N revolutions from ``t0``.
    """

    def __init__(self, sim: Simulator, t0: float, chunks: Sequence) -> None:
        self._sim = sim
        self._nl = sim.reduced.n_lateral
        # The instant at t0 itself (fixed starts put one exactly there) belongs to the window; 1e-6 rev
        # absorbs the rounding of φ(t0).
        self._first = int(np.ceil(float(sim.profile.phase(t0)) / (2 * np.pi) - 1e-6))
        self._t: list[np.ndarray] = []
        self._q: list[np.ndarray] = []
        for c in chunks:
            self.add(c)

    def add(self, chunk) -> None:
        self._t.append(chunk.keyphasor_t_s)
        self._q.append(chunk.keyphasor_q[:, :self._nl])

    def points(self, n: int) -> np.ndarray:
        """Lateral reduced coordinates at the first ``n`` keyphasor instants from ``t0``, shape (n, n_lat)."""
        t = np.concatenate(self._t)
        rev = np.rint(np.asarray(self._sim.profile.phase(t)) / (2 * np.pi)).astype(np.int64)
        sel = (rev >= self._first) & (rev < self._first + n)
        q = np.concatenate(self._q)[sel]
        if len(q) != n:  # the kernel reports every instant once; anything else is a bug, not a result
            raise RuntimeError(f"expected {n} keyphasor instants from revolution {self._first}, got {len(q)}")
        return q


def _lyapunov_decides(cls: Classification) -> bool:
    """Whether a Lyapunov vote could change ``cls`` (non-periodic, one chaos vote short of chaotic).

    The exponent costs ~30 times the rest of a value (two tight-tolerance trajectories), and the decision
    rule counts votes: with no chaos vote from the 0–1 test and the section geometry, λ1 alone cannot make
    the motion chaotic; with two it cannot make it quasi-periodic.
    """
    if cls.period is not None:
        return False
    n_chaos = sum(bool(cls.votes[t]) for t in ("zero_one", "geometry"))
    return n_chaos == CHAOS_VOTES_NEEDED - 1


# The two trajectories of the Benettin method must differ by much more than the integrator's noise
# between nearby trajectories (their adaptive steps differ, and so do the Hermite interpolation errors
# at the revolution's end, ~(2π/N)^4/384 of the orbit for N steps per revolution), yet stay in the
# linear regime: tight tolerance, >= 128 steps per revolution and a separation of 1e-4 typical amplitudes
# (~1e-8 m against orbits of ~1e-4 m) do both.
LYAPUNOV_RTOL = 1e-7
LYAPUNOV_STEPS_PER_REV = 128
LYAPUNOV_D0 = 1e-4


def _lyapunov(red: ReducedModel, params: ForceParameters, speed_rpm: float, start: ContinuationStart,
              n_revs: int) -> float:
    """Largest Lyapunov exponent (per revolution) of the revolution map from ``start`` (Benettin)."""
    profile = SpeedProfile.from_knots([0.0], [speed_rpm * RPM], phase0=start[1])
    sim = Simulator(red, profile, fs_hz=POINTS_PER_REV * speed_rpm / 60.0, rtol=LYAPUNOV_RTOL,
                    steps_per_rev_min=LYAPUNOV_STEPS_PER_REV, params=params)
    step, scale = _rotor_map(sim, POINTS_PER_REV)
    return float(largest_lyapunov(step, start[0] / scale, n_revs, d0=LYAPUNOV_D0, n_transient=10))


_REDUCED_CACHE: dict[str, ReducedModel] = {}


def _reduced(cfg: RigConfig) -> ReducedModel:
    """One reduced model per sweep configuration in this process (its values change force parameters only,
    which the reduced model does not hold)."""
    key = repr(config_to_dict(cfg))
    red = _REDUCED_CACHE.get(key)
    if red is None:
        if len(_REDUCED_CACHE) > 64:
            _REDUCED_CACHE.clear()
        red = _REDUCED_CACHE[key] = reduce_model(build_model(cfg))
    return red


# -- tasks --------------------------------------------------------------------------------------------

def values_of(points: Sequence[PointResult], direction: str) -> list[PointResult]:
    """The results of one direction, sorted by parameter value."""
    return sorted((p for p in points if p.direction == direction), key=lambda p: p.value)
