"""One constant-speed run of the nonlinear rotor: transient, recording, summary and an ``.npz`` record.

This is the batch counterpart of the live rig: it builds the model from a ``RigConfig``, integrates
``transient_revs`` revolutions that are thrown away (MODEL.md §12.1: let the lightly damped modes decay), then
records ``duration_s`` and condenses it into a JSON-ready summary (MODEL.md §12.2–§12.5). A fault schedule
(`rotor_rig.faults.FaultSchedule`, ``--faults``) acts in simulation time from the run's start, the transient
included, and is recorded with the run.

Errors speak in this module's argument names (``speed_rpm``, ``duration_s``, ``transient_revs``, ``fs_hz``),
so that a caller such as the CLI can map them to its own flag names.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import math
import os
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .arrays import frozen, readonly
from .config import PROBE_RATE_RANGE_HZ, RigConfig, config_from_dict, config_to_dict, validate_speed_rpm
from .errors import ConfigError
from .faults import FaultSchedule, parse_faults
from .fe.assembly import X, Y
from .model import build_model
from .reduced_model import ReducedModel, reduce_model
from .signal.spectrum import dominant_lines, order_spectrum
from .solver.simulator import Simulator
from .speed import SpeedProfile

__all__ = ["ARRAY_FIELDS", "MAX_SOLVER_STEPS", "SimulationResult", "available_memory_bytes",
           "check_output_memory", "load_npz", "run_constant_speed", "save_npz", "size_text", "summarize"]

# Spectral lines kept in the summary, and the floor below which a bin is not a line (relative to the largest).
N_LINES = 5
MIN_LINE_REL = 0.01
POINTS_PER_REV = 64


@dataclass(frozen=True)
class SimulationResult:
    """The recorded part of one constant-speed run (read-only arrays, N samples at ``fs_hz``).

    Attributes
    ----------
    t_s : numpy.ndarray
        Sample times [s], on the grid k / fs_hz, after the transient.
    phase_rad, speed_rad_s : numpy.ndarray
        Shaft phase φ [rad] and speed Ω [rad/s] at the samples.
    disk1_x_m, disk1_y_m, disk2_x_m, disk2_y_m : numpy.ndarray
        Centre displacement of Disk 1 and Disk 2 [m], shape (N,).
    bearing_x_m, bearing_y_m : numpy.ndarray
        Journal displacement at the two bearings [m], shape (N, 2), column j is ``bearing.nodes[j]``.
    eccentricity_ratio : numpy.ndarray
        Journal eccentricity e / C of each bearing [-], shape (N, 2).
    poincare_t_s, poincare_x_m, poincare_y_m : numpy.ndarray
        Keyphasor instants (φ = 2πk) [s] and the Disk-2 position there [m]: the Poincaré section.
    in_contact : numpy.ndarray
        Rub contact flag at the rub node (bool), shape (N,).
    rub_normal_force_n, rub_penetration_m, rub_friction_torque_nm : numpy.ndarray
        Rub normal force [N], penetration [m] and friction torque [N m], shape (N,).
    config : RigConfig
        The configuration the run used.
    summary : dict
        JSON-ready condensed result; see :func:`summarize` for the keys.
    faults : FaultSchedule
        The fault schedule of the run (times from the run's start, the transient included); empty: none.
    """

    t_s: np.ndarray
    phase_rad: np.ndarray
    speed_rad_s: np.ndarray
    disk1_x_m: np.ndarray
    disk1_y_m: np.ndarray
    disk2_x_m: np.ndarray
    disk2_y_m: np.ndarray
    bearing_x_m: np.ndarray
    bearing_y_m: np.ndarray
    eccentricity_ratio: np.ndarray
    poincare_t_s: np.ndarray
    poincare_x_m: np.ndarray
    poincare_y_m: np.ndarray
    in_contact: np.ndarray
    rub_normal_force_n: np.ndarray
    rub_penetration_m: np.ndarray
    rub_friction_torque_nm: np.ndarray
    config: RigConfig
    summary: dict[str, Any]
    faults: FaultSchedule = field(default_factory=FaultSchedule.empty)

    @property
    def speed_rpm(self) -> float:
        """The run's constant speed [rpm]."""
        return float(self.summary["speed_rpm"])


ARRAY_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(SimulationResult)
                                      if f.name not in ("config", "summary", "faults"))


# A run needs at least (revolutions x solver.steps_per_rev_min) solver steps (the step never exceeds
# T_rev / steps_per_rev_min); this solver takes 25 000-50 000 steps per second on one core, so 1e8 steps is
# an hour or more of integration. Longer runs are refused up front rather than left to look like a hang.
MAX_SOLVER_STEPS = 1.0e8
# Memory used up to the first figure, in float64 values per recorded sample: the chunk (t, q, v, Ω, φ:
# 2n + 3), plus the result arrays and their temporaries (about 30). The transient keeps no samples
# (`Simulator.skip_samples`).
_FLOATS_PER_SAMPLE_EXTRA = 30


def _check_run_args(cfg: RigConfig, speed_rpm: float, duration_s: float, transient_revs: float,
                    fs_hz: float | None) -> float:
    speed = validate_speed_rpm(speed_rpm, cfg, key="speed_rpm", use="integrate")

    def number(v: object) -> bool:
        return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)

    if not (number(duration_s) and duration_s > 0):
        raise ConfigError("duration_s", duration_s, "a finite number > 0 (s)")
    if not (number(transient_revs) and transient_revs >= 0):
        raise ConfigError("transient_revs", transient_revs, "a finite number of revolutions >= 0")
    if transient_revs > 0 and speed == 0:
        raise ConfigError("transient_revs", transient_revs, "0 at speed_rpm = 0 (a shaft at rest turns no "
                                                            "revolutions)")
    lo, hi = PROBE_RATE_RANGE_HZ
    if fs_hz is not None and not (number(fs_hz) and lo <= fs_hz <= hi):
        raise ConfigError("fs_hz", fs_hz, f"a finite sample rate in [{lo:g}, {hi:g}] (Hz), the range of "
                                          "solver.probe_rate_hz")
    fs = cfg.solver.probe_rate_hz if fs_hz is None else float(fs_hz)
    if round(duration_s * fs) < 1:
        # No sample would be recorded: the summary would report a zero orbit as if it were one.
        raise ConfigError("duration_s", duration_s, f"at least one sample period, 1/fs_hz = {1 / fs:.3g} s")
    _check_work(cfg, speed, duration_s, transient_revs)
    return speed


def _check_work(cfg: RigConfig, speed_rpm: float, duration_s: float, transient_revs: float) -> None:
    """Refuse a run whose least number of solver steps exceeds :data:`MAX_SOLVER_STEPS`."""
    spr = cfg.solver.steps_per_rev_min
    # Below 1 rad/s the kernel bounds the step by the period at 1 rad/s (kernel.advance, h_max).
    rev_per_s = max(speed_rpm / 60.0, 1.0 / (2 * math.pi))
    recorded_revs = duration_s * rev_per_s
    steps = (transient_revs + recorded_revs) * spr
    if steps <= MAX_SOLVER_STEPS:
        return
    key, value = ("transient_revs", transient_revs) if transient_revs > recorded_revs else \
        ("duration_s", duration_s)
    raise ConfigError(key, value, f"a run that can finish: {transient_revs:.3g} transient + "
                                  f"{recorded_revs:.3g} recorded revolutions x solver.steps_per_rev_min = "
                                  f"{spr} need at least {steps:.3g} solver steps, more than the limit of "
                                  f"{MAX_SOLVER_STEPS:.0e} (about an hour at 25 000-50 000 steps/s)")


def available_memory_bytes() -> int:
    """Memory a run may use: MemAvailable of /proc/meminfo where there is one, else the physical memory."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError, AttributeError):
        return 1 << 62  # unknown: do not refuse


def size_text(n_bytes: float) -> str:
    """``n_bytes`` in B, KiB ... PiB, three significant digits."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if n_bytes < 1024 or unit == "PiB":
            return f"{n_bytes:.3g} {unit}"
        n_bytes /= 1024
    raise AssertionError("unreachable")


def check_output_memory(n_coordinates: int, duration_s: float, fs_hz: float,
                        available_bytes: int | None = None) -> None:
    """Refuse a run whose sample buffers would not fit in memory, before any of them is allocated.

    Parameters
    ----------
    n_coordinates : int
        Reduced coordinates n of the model (a sample holds 2n values).
    duration_s : float
        Recorded time [s] (the transient keeps no samples).
    fs_hz : float
        Output sample rate [Hz].
    available_bytes : int, optional
        The limit; default the memory available now (``MemAvailable``).

    Raises
    ------
    ConfigError
        Key ``"duration_s"`` when the recording is too large.
    """
    limit = available_memory_bytes() if available_bytes is None else available_bytes
    n_rec = duration_s * fs_hz
    recorded = n_rec * 8 * (2 * n_coordinates + 3 + _FLOATS_PER_SAMPLE_EXTRA)
    if recorded > limit:
        raise ConfigError("duration_s", duration_s,
                          f"a recording that fits in memory: {n_rec:.3g} samples at {fs_hz:g} Hz need about "
                          f"{size_text(recorded)}, more than the {size_text(limit)} available (shorten "
                          "duration_s or lower fs_hz)")


def run_constant_speed(cfg: RigConfig, speed_rpm: float, duration_s: float, transient_revs: float = 0,
                       fs_hz: float | None = None, *, reduced: ReducedModel | None = None,
                       rtol: float | None = None, faults: FaultSchedule | None = None) -> SimulationResult:
    """Integrate the rotor at constant speed from its static equilibrium and record the steady part.

    Parameters
    ----------
    cfg : RigConfig
        Rig configuration.
    speed_rpm : float
        Shaft speed [rpm], within ``[solver.min_speed_rpm, solver.max_speed_rpm]`` for oil-film bearings.
    duration_s : float
        Recorded time after the transient [s], > 0 (rounded to whole samples).
    transient_revs : float
        Revolutions integrated first and not recorded, >= 0 (MODEL.md §12.1 recommends >= 200).
    fs_hz : float, optional
        Output sample rate [Hz], in ``config.PROBE_RATE_RANGE_HZ`` ([100, 1e6]); default
        ``solver.probe_rate_hz``. The Poincaré points do not depend on it.
    reduced : ReducedModel, optional
        A model already reduced from ``cfg`` (saves the build when running many speeds).
    rtol : float, optional
        Integrator relative tolerance; default ``solver.rtol``.
    faults : FaultSchedule, optional
        Faults that step or ramp during the run, at simulation times from its start (the transient
        included: the recording starts at ``transient_revs`` revolutions).

    Returns
    -------
    SimulationResult
        Recorded arrays and their summary.

    Raises
    ------
    ConfigError
        For a speed, duration, transient or sample rate out of range (keys named after the arguments), a
        run of more than :data:`MAX_SOLVER_STEPS` solver steps, sample buffers larger than the memory
        available (:func:`check_output_memory`), or a fault entry that cannot apply (its key named, with its
        range): refused before any integration.
    DivergenceError
        If the integration diverges, or its step size collapses (a model too stiff to integrate).
    """
    speed = _check_run_args(cfg, speed_rpm, duration_s, transient_revs, fs_hz)
    faults = FaultSchedule.empty() if faults is None else faults
    faults.check(cfg)
    red = reduced if reduced is not None else reduce_model(build_model(cfg))
    transient_s = transient_revs * 60.0 / speed if transient_revs > 0 else 0.0
    check_output_memory(red.n, duration_s, cfg.solver.probe_rate_hz if fs_hz is None else fs_hz)
    sim = Simulator(red, SpeedProfile.constant(speed), fs_hz=fs_hz, rtol=rtol,
                    params=faults.parameters_at(cfg, 0.0))
    faults.apply(sim, cfg)
    if transient_revs > 0:
        sim.skip(transient_s)
    chunk = sim.advance(duration_s)
    d2 = cfg.disk2.node
    xy = sim.nodes_xy(chunk, [cfg.disk1.node, d2, *red.model.bearing_nodes])
    xy.flags.writeable = False  # its rows are the result's arrays (`frozen` keeps views of it)
    x1, y1, x2, y2, bx1, by1, bx2, by2 = xy
    rub = sim.contact(chunk)
    arrays = {
        "t_s": chunk.t_s,
        "phase_rad": chunk.phase_rad,
        "speed_rad_s": chunk.speed_rad_s,
        "disk1_x_m": x1,
        "disk1_y_m": y1,
        "disk2_x_m": x2,
        "disk2_y_m": y2,
        "bearing_x_m": np.stack([bx1, bx2], axis=1),
        "bearing_y_m": np.stack([by1, by2], axis=1),
        "eccentricity_ratio": sim.eccentricity_ratios(chunk),
        "poincare_t_s": chunk.keyphasor_t_s,
        "poincare_x_m": chunk.keyphasor_q @ red.physical(d2, X),
        "poincare_y_m": chunk.keyphasor_q @ red.physical(d2, Y),
        "in_contact": rub.in_contact,
        "rub_normal_force_n": rub.normal_force_n,
        "rub_penetration_m": rub.penetration_m,
        "rub_friction_torque_nm": rub.friction_torque_nm,
    }
    arrays = {k: frozen(v) for k, v in arrays.items()}  # fresh arrays: read-only without a copy
    st = sim.stats
    summary = summarize(arrays, cfg, speed_rpm=speed, transient_revs=transient_revs, fs_hz=sim.fs_hz)
    summary.update({
        "steps": int(st.steps),
        "rejected_steps": int(st.rejected),
        "wall_s": float(st.wall_s),
        # The kernel's own clock (transient included); None rather than NaN so the summary stays valid JSON.
        "rtf": float(st.simulated_s / st.wall_s) if st.wall_s > 0 else None,
        "faults": [{"t_s": e.t_s, "key": e.key, "value": e.value, "ramp_s": e.ramp_s}
                   for e in faults.entries],
    })
    return SimulationResult(**arrays, config=cfg, summary=summary, faults=faults)


def summarize(arrays: dict[str, np.ndarray], cfg: RigConfig, *, speed_rpm: float, transient_revs: float,
              fs_hz: float) -> dict[str, Any]:
    """Condense recorded arrays into the run summary (plain Python types, JSON-ready).

    Parameters
    ----------
    arrays : dict of numpy.ndarray
        The :data:`ARRAY_FIELDS` of a run.
    cfg : RigConfig
        Supplies the rub clearance.
    speed_rpm, transient_revs, fs_hz : float
        The run's speed [rpm], transient [revolutions] and sample rate [Hz].

    Returns
    -------
    dict
        ``speed_rpm``, ``duration_s`` (recorded, s), ``transient_revs``, ``fs_hz``,
        ``max_disk2_radius_m``, ``rub_clearance_m`` (δ), ``contact_fraction`` (share of samples in rub
        contact), ``max_eccentricity_ratio`` (list, one per bearing, over the recording),
        ``spectral_lines`` (Disk-2 x: list of ``{"order", "amplitude_m"}``, strongest first; empty if less
        than one revolution was recorded) and ``poincare_points``. :func:`run_constant_speed` adds
        ``steps``, ``rejected_steps`` (transient included), ``wall_s`` and ``rtf`` (simulated seconds per
        wall-clock second of the integrator) and ``faults`` (the fault schedule: a list of ``{"t_s", "key",
        "value", "ramp_s"}``, times from the run's start, the transient included).
    """
    x2, y2 = arrays["disk2_x_m"], arrays["disk2_y_m"]
    n = len(x2)
    lines: list[dict[str, float]] = []
    phase = arrays["phase_rad"]
    if n >= 2 and phase[-1] - phase[0] >= 2 * np.pi:
        orders, amp = order_spectrum(x2, phase, POINTS_PER_REV)
        found = dominant_lines(orders, amp, N_LINES, MIN_LINE_REL)
        lines = [{"order": o, "amplitude_m": a} for o, a in found]
    ecc = arrays["eccentricity_ratio"]
    return {
        "speed_rpm": float(speed_rpm),
        "duration_s": n / float(fs_hz),
        "transient_revs": transient_revs,
        "fs_hz": float(fs_hz),
        "max_disk2_radius_m": float(np.hypot(x2, y2).max()) if n else 0.0,
        "rub_clearance_m": float(cfg.rub.clearance),
        "contact_fraction": float(np.mean(arrays["in_contact"])) if n else 0.0,
        "max_eccentricity_ratio": [float(v) for v in ecc.max(axis=0)] if n else [0.0, 0.0],
        "spectral_lines": lines,
        "poincare_points": int(len(arrays["poincare_t_s"])),
    }


def save_npz(result: SimulationResult, path: str | Path) -> Path:
    """Write a run to an ``.npz`` file: every array, the summary, the configuration and the version.

    Parameters
    ----------
    result : SimulationResult
        The run.
    path : str or Path
        Target file; parent directories are created. The file is written under a temporary name and
        renamed, so a crash never leaves a half-written record behind.

    Returns
    -------
    Path
        The written file.

    Notes
    -----
    Besides the :data:`ARRAY_FIELDS`, the archive holds 0-d string arrays ``summary_json``, ``config_json``
    (:func:`~rotor_rig.config.config_to_dict`), ``faults`` (the fault schedule in the text form of
    ``--faults``, which `rotor_rig.faults.parse_faults` reads back; "" for none), ``rotor_rig_version`` and
    ``created_utc`` (ISO 8601); it loads with ``numpy.load(path)`` (no pickle) or :func:`load_npz`.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload: dict[str, np.ndarray] = {k: np.asarray(getattr(result, k)) for k in ARRAY_FIELDS}
    payload["summary_json"] = np.array(json.dumps(result.summary))
    payload["config_json"] = np.array(json.dumps(config_to_dict(result.config)))
    payload["faults"] = np.array(result.faults.text())
    payload["rotor_rig_version"] = np.array(__version__)
    payload["created_utc"] = np.array(_dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"))
    # A unique name beside the target (same file system, so the rename is atomic); opened with "xb" rather
    # than mkstemp so the file gets the user's umask permissions, not 0600.
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    try:
        with tmp.open("xb") as fh:
            np.savez(fh, **payload)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def load_npz(path: str | Path) -> SimulationResult:
    """Read a run written by :func:`save_npz` back into a :class:`SimulationResult`.

    Raises
    ------
    ConfigError
        If the stored configuration is no longer valid for this version of rotor_rig.
    KeyError
        If the file lacks an array of :data:`ARRAY_FIELDS`.
    """
    with np.load(Path(path), allow_pickle=False) as data:
        arrays = {k: readonly(data[k]) for k in ARRAY_FIELDS}
        summary = json.loads(str(data["summary_json"]))
        cfg = config_from_dict(json.loads(str(data["config_json"])))
        # Files from before fault schedules have none.
        text = str(data["faults"]) if "faults" in data.files else ""
    faults = parse_faults(text, "faults") if text else FaultSchedule.empty()
    return SimulationResult(**arrays, config=cfg, summary=summary, faults=faults)
