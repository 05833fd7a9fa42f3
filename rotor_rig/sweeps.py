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

One ``RotorModel`` per process serves all values; each value gets its own `Simulator`. Work is split into
independent tasks (one per continuation direction, or batches of fixed-start values) that run on local
processes or on a Dask distributed cluster with identical results.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from multiprocessing import get_context

import numpy as np

from .classify import Classification, classify, largest_lyapunov
from .classify.decision import CHAOS_VOTES_NEEDED
from .config import RigConfig, config_to_dict
from .errors import ClusterError, ConfigError, DivergenceError, RotorRigError
from .fe.assembly import X, Y
from .model import build_model
from .reduced_model import reduce_model
from .signal.spectrum import order_spectrum
from .solver.simulator import Simulator
from .speed import RPM, SpeedProfile

#: Swept parameter → (unit, config keys it sets). ``speed`` sets the constant run speed.
SWEEP_KINDS: dict[str, tuple[str, tuple[str, ...]]] = {
    "speed": ("rpm", ()),
    "eccentricity": ("m", ("disk1.eccentricity", "disk2.eccentricity")),
    "gap": ("m", ("rub.clearance",)),
    "stiffness": ("N/m^1.5", ("rub.stiffness",)),
}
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
        if self.kind == "speed" and v[0] <= 0:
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
    keys = SWEEP_KINDS[kind][1]
    return cfg.with_overrides({k: value for k in keys}) if keys else cfg


def _speed(spec: SweepSpec, value: float) -> float:
    return value if spec.kind == "speed" else spec.speed_rpm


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


State = tuple[np.ndarray, float]  # lateral state z and phase φ mod 2π handed from one value to the next


def run_value(cfg: RigConfig, spec: SweepSpec, value: float, direction: str,
              start: State | None = None) -> tuple[PointResult, State | None]:
    """Run one sweep value; return its result and the final (lateral state, phase) for continuation.

    ``start`` is the previous value's (lateral state z, phase φ mod 2π); ``None`` starts from the static
    equilibrium. A diverged value is reported (``diverged`` set, classification "diverged") and breaks the
    continuation chain: the next value restarts from its static equilibrium.
    """
    wall0 = time.perf_counter()
    vcfg = config_for(cfg, spec.kind, value)
    speed_rpm = _speed(spec, value)
    red = _reduced(vcfg)
    f_rot = speed_rpm / 60.0
    phase0 = 0.0 if start is None else float(start[1])
    profile = SpeedProfile.from_knots([0.0], [speed_rpm * RPM], phase0=phase0)
    # Output exactly POINTS_PER_REV samples per revolution: the spectrum needs no resampling and the
    # revolution map is a whole number of samples.
    sim = Simulator(red, profile, fs_hz=POINTS_PER_REV * f_rot, rtol=spec.rtol)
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
        first = classify(np.column_stack([px, py]), series=px, contact_fraction=float(contact.mean()),
                         max_radius=float(np.hypot(x, y).max()), clearance=delta, orbit_extent=extent)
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
            ecc = np.maximum(ecc, sim.eccentricity_ratios(more).max(axis=0))
            x, y = mx, my
        # Hand on the state at the last output sample, with its phase: the next value starts exactly there.
        end = (np.concatenate([last.q[-1, :nl], last.v[-1, :nl]]),
               float(np.mod(last.phase_rad[-1], 2 * np.pi)))
        section_xy = np.column_stack([px, py])
        evidence = dict(series=px, contact_fraction=contact_frac, max_radius=r_max, clearance=delta,
                        orbit_extent=extent, spectrum=(orders[keep], amp[keep]))
        cls = classify(section_xy, **evidence)
        if spec.lyapunov == "always" or (spec.lyapunov == "auto" and _lyapunov_decides(cls)):
            try:
                lyap = _lyapunov(vcfg, red, speed_rpm, end, spec.lyapunov_revs)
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


def _lyapunov(cfg: RigConfig, red, speed_rpm: float, start: State, n_revs: int) -> float:
    """Largest Lyapunov exponent (per revolution) of the revolution map from ``start`` (Benettin)."""
    profile = SpeedProfile.from_knots([0.0], [speed_rpm * RPM], phase0=start[1])
    sim = Simulator(red, profile, fs_hz=POINTS_PER_REV * speed_rpm / 60.0, rtol=LYAPUNOV_RTOL,
                    steps_per_rev_min=LYAPUNOV_STEPS_PER_REV)
    step, scale = _rotor_map(sim, POINTS_PER_REV)
    return float(largest_lyapunov(step, start[0] / scale, n_revs, d0=LYAPUNOV_D0, n_transient=10))


_REDUCED_CACHE: dict[str, object] = {}


def _reduced(cfg: RigConfig):
    """One reduced model per distinct configuration in this process (sweep values share most of them)."""
    key = repr(config_to_dict(cfg))
    red = _REDUCED_CACHE.get(key)
    if red is None:
        if len(_REDUCED_CACHE) > 64:
            _REDUCED_CACHE.clear()
        red = _REDUCED_CACHE[key] = reduce_model(build_model(cfg))
    return red


# -- tasks --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Task:
    """A unit of work: values run in order, each starting from the previous one if ``chain``."""

    values: tuple[float, ...]
    direction: str
    chain: bool


def plan_tasks(spec: SweepSpec, n_workers: int) -> list[Task]:
    """Split the sweep into independent tasks (continuation chains, or batches of fixed starts).

    Fixed-start batches take every n-th value (value i goes to batch i mod n): neighbouring values cost
    about the same (a non-periodic stretch is recorded 4× longer), so interleaving keeps the batches even
    and the workers busy to the end. Results do not depend on the split.
    """
    if n_workers < 1:
        raise ConfigError("--workers", n_workers, "an integer >= 1")
    if spec.initial == "continuation":
        return [Task(tuple(spec.values) if d == "up" else tuple(spec.values[::-1]), d, True)
                for d in spec.directions]
    n_batches = max(1, min(len(spec.values), 4 * n_workers))
    return [Task(tuple(spec.values[b::n_batches]), "fixed", False) for b in range(n_batches)]


def run_task(cfg_dict: dict, spec: SweepSpec, task: Task,
             progress: Callable[[PointResult], None] | None = None) -> list[PointResult]:
    """Run one task (top-level and picklable, so process pools and Dask workers can call it)."""
    from .config import config_from_dict

    cfg = config_from_dict(cfg_dict)
    out = []
    state = None
    for v in task.values:
        res, end = run_value(cfg, spec, v, task.direction, state if task.chain else None)
        state = end
        out.append(res)
        if progress is not None:
            progress(res)
    return out


# Local worker processes report each finished value through this queue (set by the pool's initializer),
# so the progress bar moves per value even when a task is a whole continuation chain.
_PROGRESS_QUEUE = None


def _init_local_worker(queue) -> None:
    global _PROGRESS_QUEUE
    _PROGRESS_QUEUE = queue


def _run_task_local(cfg_dict: dict, spec: SweepSpec, task: Task) -> list[PointResult]:
    queue = _PROGRESS_QUEUE
    return run_task(cfg_dict, spec, task, None if queue is None else (lambda _: queue.put(1)))


def _run_task_dask(cfg_dict: dict, spec: SweepSpec, task: Task, topic: str) -> list[PointResult]:
    """`run_task` on a Dask worker, logging an event per finished value for the client's progress bar."""
    from distributed import get_worker

    worker = get_worker()
    return run_task(cfg_dict, spec, task, lambda _: worker.log_event(topic, 1))


def check_scheduler_address(address: str) -> tuple[str, int]:
    """(host, port) of a ``tcp://HOST:PORT`` scheduler address; else `ConfigError` naming ``--scheduler``."""
    valid = "an address tcp://HOST:PORT (the Dask scheduler's, e.g. tcp://127.0.0.1:8786)"
    if not isinstance(address, str) or not address.startswith("tcp://"):
        raise ConfigError("--scheduler", address, valid)
    host, sep, port = address[len("tcp://"):].rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ConfigError("--scheduler", address, valid)
    return host.strip("[]"), int(port)


def run_sweep(cfg: RigConfig, spec: SweepSpec, *, workers: int | None = None, scheduler: str | None = None,
              progress: Callable[[int, int], None] | None = None,
              connect_timeout_s: float = 10.0) -> SweepResult:
    """Run a sweep locally (``workers`` processes, default all cores) or on a Dask scheduler address.

    Parameters
    ----------
    cfg : RigConfig
        Everything but the swept parameter.
    spec : SweepSpec
    workers : int, optional
        Local processes (default ``os.cpu_count()``); 1 runs in this process. Ignored with ``scheduler``.
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a running ``dask.distributed`` scheduler whose workers can import rotor_rig
        (the same installation); the tasks are split over the cluster's threads. Give each worker process
        one thread (``dask worker ADDR --nworkers N --nthreads 1``, with ``NUMBA_NUM_THREADS=1``): the
        integrator holds the GIL, so threads of one process would take turns.
    progress : callable, optional
        Called as ``progress(done, total)`` after each finished value, from this thread.
    connect_timeout_s : float
        How long to try reaching the scheduler, and then to wait for its first worker.

    Returns
    -------
    SweepResult
        Continuation runs in task order (directions as given, values in run order); fixed-start runs
        sorted by value. The numbers do not depend on ``workers`` or on where the tasks ran.

    Raises
    ------
    ConfigError
        A malformed scheduler address or worker count.
    ClusterError
        The scheduler cannot be reached, has no workers, or a task failed there for a reason other than a
        rotor_rig error (which is re-raised as is).
    """
    wall0 = time.perf_counter()
    cfg_dict = config_to_dict(cfg)
    if workers is not None and workers < 1:
        raise ConfigError("--workers", workers, "an integer >= 1")
    total = len(spec.values) * (len(spec.directions) if spec.initial == "continuation" else 1)
    done = 0

    def tick(n: int = 1) -> None:
        nonlocal done
        done = min(total, done + n)
        if progress is not None:
            progress(done, total)

    if scheduler:
        check_scheduler_address(scheduler)
        results, where = _run_dask(scheduler, cfg_dict, spec, tick, connect_timeout_s)
    else:
        n_workers = workers or os.cpu_count() or 1
        tasks = plan_tasks(spec, n_workers)
        if n_workers == 1 or len(tasks) == 1:
            results = [run_task(cfg_dict, spec, t, lambda _: tick()) for t in tasks]
            where = "local (1 process)"
        else:
            n_proc = min(n_workers, len(tasks))
            results = _run_local_pool(n_proc, cfg_dict, spec, tasks, tick)
            where = f"local ({n_proc} processes)"
    if done < total:  # the last per-value reports can arrive after their task's result
        tick(total - done)
    points = [p for r in results for p in r]
    if spec.initial == "fixed":
        points.sort(key=lambda p: p.value)
    from . import __version__

    return SweepResult(spec, cfg_dict, points, time.perf_counter() - wall0, where,
                       {"rotor_rig": __version__, "seed": 0, "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")})


def _run_local_pool(n_proc: int, cfg_dict: dict, spec: SweepSpec, tasks: list[Task],
                    tick: Callable[[int], None]) -> list[list[PointResult]]:
    """Run ``tasks`` on ``n_proc`` spawned processes, ticking once per finished value."""
    import queue as queue_mod
    from concurrent.futures import FIRST_COMPLETED, wait

    # spawn, not fork: the parent may hold threads (a Dask client, a progress thread) and numba state.
    ctx = get_context("spawn")
    queue = ctx.Queue()
    results: list[list[PointResult]] = [[] for _ in tasks]

    def drain() -> None:
        n = 0
        while True:
            try:
                n += queue.get_nowait()
            except queue_mod.Empty:
                break
        if n:
            tick(n)

    pool = ProcessPoolExecutor(max_workers=n_proc, mp_context=ctx, initializer=_init_local_worker,
                               initargs=(queue,))
    try:
        futs = {pool.submit(_run_task_local, cfg_dict, spec, t): i for i, t in enumerate(tasks)}
        pending = set(futs)
        while pending:
            finished, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            drain()
            for fut in finished:
                results[futs[fut]] = fut.result()
    except BaseException:
        # An error or Ctrl-C: a continuation chain still running elsewhere could take minutes, and its
        # result is no longer wanted. The executor has no public way to stop its own workers on 3.11.
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    else:
        pool.shutdown(wait=True)
    finally:
        queue.close()
    return results


def _run_dask(address: str, cfg_dict: dict, spec: SweepSpec, tick: Callable[[int], None],
              connect_timeout_s: float) -> tuple[list[list[PointResult]], str]:
    """Run the sweep's tasks on the Dask cluster at ``address``; ticks come from the workers' events."""
    import threading
    import uuid

    from distributed import Client
    from distributed import wait as dask_wait

    try:
        client = Client(address, timeout=connect_timeout_s)
    except (OSError, TimeoutError) as err:
        raise ClusterError(f"cannot connect to the Dask scheduler at {address}: {_one_line(err)}") from None
    with client:
        try:
            client.wait_for_workers(1, timeout=connect_timeout_s)
        except (OSError, TimeoutError):
            raise ClusterError(f"the Dask scheduler at {address} has no workers "
                               f"(waited {connect_timeout_s:g} s)") from None
        n_threads = sum(client.nthreads().values()) or 1
        tasks = plan_tasks(spec, n_threads)
        # Events arrive on the client's event-loop thread; count them there, tick from this thread.
        topic = f"rotor_rig-sweep-{uuid.uuid4().hex}"
        lock = threading.Lock()
        arrived = [0]

        def on_event(_event: object) -> None:
            with lock:
                arrived[0] += 1

        client.subscribe_topic(topic, on_event)
        reported = 0
        try:
            futures = [client.submit(_run_task_dask, cfg_dict, spec, t, topic, pure=False) for t in tasks]
            pending = set(futures)
            while pending:
                try:
                    dask_wait(list(pending), timeout=0.25, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    pass
                pending = {f for f in pending if not f.done()}
                with lock:
                    new, reported = arrived[0] - reported, arrived[0]
                if new:
                    tick(new)
            results = []
            for f in futures:
                try:
                    results.append(f.result())
                except RotorRigError:
                    raise
                except Exception as err:  # a worker that cannot import rotor_rig, a lost worker
                    raise ClusterError(f"a sweep task failed on the Dask cluster at {address}: "
                                       f"{type(err).__name__}: {_one_line(err)}") from None
        finally:
            client.unsubscribe_topic(topic)
    return results, f"dask {address} ({n_threads} worker threads)"


def _one_line(err: BaseException) -> str:
    return " ".join(str(err).split()) or type(err).__name__


def values_of(points: Sequence[PointResult], direction: str) -> list[PointResult]:
    """The results of one direction, sorted by parameter value."""
    return sorted((p for p in points if p.direction == direction), key=lambda p: p.value)
