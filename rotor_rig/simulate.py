"""One constant-speed run of the nonlinear rotor: transient, recording, summary and an ``.npz`` record.

This is the batch counterpart of the live rig: it builds the model from a ``RigConfig``, integrates
``transient_revs`` revolutions that are thrown away (MODEL.md §12.1: let the lightly damped modes decay), then
records ``duration_s`` and condenses it into a JSON-ready summary (MODEL.md §12.2–§12.5).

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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .arrays import readonly
from .config import RigConfig, config_from_dict, config_to_dict, validate_speed_rpm
from .errors import ConfigError
from .fe.assembly import X, Y
from .model import build_model
from .reduced_model import ReducedModel, reduce_model
from .signal.spectrum import dominant_lines, order_spectrum
from .solver.simulator import Chunk, Simulator
from .speed import SpeedProfile

__all__ = ["ARRAY_FIELDS", "SimulationResult", "load_npz", "run_constant_speed", "save_npz", "summarize"]

# Spectral lines kept in the summary, and the floor below which a bin is not a line (relative to the largest).
N_LINES = 5
MIN_LINE_REL = 0.01
POINTS_PER_REV = 64
# Simulated seconds per kernel call. The compiled kernel does not look at signals, so a long run in one call
# could not be interrupted; chunking costs nothing in accuracy (the Simulator's samples do not depend on
# chunk length, MODEL.md §11.3).
CHUNK_S = 0.5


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

    @property
    def speed_rpm(self) -> float:
        """The run's constant speed [rpm]."""
        return float(self.summary["speed_rpm"])


ARRAY_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(SimulationResult)
                                      if f.name not in ("config", "summary"))


def _check_run_args(cfg: RigConfig, speed_rpm: float, duration_s: float, transient_revs: float,
                    fs_hz: float | None) -> float:
    speed = validate_speed_rpm(speed_rpm, cfg, key="speed_rpm")
    s = cfg.solver
    if cfg.bearing.model == "capone" and speed < s.min_speed_rpm:
        raise ConfigError("speed_rpm", speed_rpm,
                          f"a finite speed in [{s.min_speed_rpm:g}, {s.max_speed_rpm:g}] (rpm; "
                          f"solver.min_speed_rpm..solver.max_speed_rpm: the oil film needs rotation)")

    def number(v: object) -> bool:
        return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)

    if not (number(duration_s) and duration_s > 0):
        raise ConfigError("duration_s", duration_s, "a finite number > 0 (s)")
    if not (number(transient_revs) and transient_revs >= 0):
        raise ConfigError("transient_revs", transient_revs, "a finite number of revolutions >= 0")
    if fs_hz is not None and not (number(fs_hz) and fs_hz > 0):
        raise ConfigError("fs_hz", fs_hz, "a finite sample rate > 0 (Hz)")
    return speed


def run_constant_speed(cfg: RigConfig, speed_rpm: float, duration_s: float, transient_revs: float = 0,
                       fs_hz: float | None = None, *, reduced: ReducedModel | None = None,
                       rtol: float | None = None) -> SimulationResult:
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
        Output sample rate [Hz]; default ``solver.probe_rate_hz``. The Poincaré points do not depend on it.
    reduced : ReducedModel, optional
        A model already reduced from ``cfg`` (saves the build when running many speeds).
    rtol : float, optional
        Integrator relative tolerance; default ``solver.rtol``.

    Returns
    -------
    SimulationResult
        Recorded arrays and their summary.

    Raises
    ------
    ConfigError
        For a speed, duration, transient or sample rate out of range (keys named after the arguments).
    DivergenceError
        If the integration diverges.
    """
    speed = _check_run_args(cfg, speed_rpm, duration_s, transient_revs, fs_hz)
    red = reduced if reduced is not None else reduce_model(build_model(cfg))
    sim = Simulator(red, SpeedProfile.constant(speed), fs_hz=fs_hz, rtol=rtol)
    if transient_revs > 0:
        _advance(sim, transient_revs * 60.0 / speed, keep=False)
    chunk = _advance(sim, duration_s, keep=True)
    d1, d2 = cfg.disk1.node, cfg.disk2.node
    b1, b2 = red.model.bearing_nodes
    x1, y1 = sim.node_xy(chunk, d1)
    x2, y2 = sim.node_xy(chunk, d2)
    bx1, by1 = sim.node_xy(chunk, b1)
    bx2, by2 = sim.node_xy(chunk, b2)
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
    arrays = {k: readonly(v) for k, v in arrays.items()}
    st = sim.stats
    summary = summarize(arrays, cfg, speed_rpm=speed, transient_revs=transient_revs, fs_hz=sim.fs_hz)
    summary.update({
        "steps": int(st.steps),
        "rejected_steps": int(st.rejected),
        "wall_s": float(st.wall_s),
        # The kernel's own clock (transient included); None rather than NaN so the summary stays valid JSON.
        "rtf": float(st.simulated_s / st.wall_s) if st.wall_s > 0 else None,
    })
    return SimulationResult(**arrays, config=cfg, summary=summary)


def _advance(sim: Simulator, duration_s: float, *, keep: bool) -> Chunk:
    """Advance ``duration_s`` (whole samples) in pieces of at most :data:`CHUNK_S`; join them if ``keep``."""
    n_total = int(round(duration_s * sim.fs_hz))
    per_call = max(1, int(round(CHUNK_S * sim.fs_hz)))
    pieces: list[Chunk] = []
    done = 0
    while done < n_total or not pieces:
        n = min(per_call, n_total - done)
        piece = sim.advance_samples(n)
        done += n
        if keep or not pieces:
            pieces.append(piece)
        else:
            pieces[0] = piece  # a transient piece is dropped as soon as the next one exists
    if len(pieces) == 1:
        return pieces[0]
    fields = ("t_s", "q", "v", "keyphasor_t_s", "keyphasor_q", "keyphasor_v", "speed_rad_s", "phase_rad")
    joined = {f: np.concatenate([getattr(p, f) for p in pieces]) for f in fields}
    return Chunk(fs_hz=sim.fs_hz, **joined)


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
        wall-clock second of the integrator).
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
    (:func:`~rotor_rig.config.config_to_dict`), ``rotor_rig_version`` and ``created_utc`` (ISO 8601); it
    loads with ``numpy.load(path)`` (no pickle) or :func:`load_npz`.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload: dict[str, np.ndarray] = {k: np.asarray(getattr(result, k)) for k in ARRAY_FIELDS}
    payload["summary_json"] = np.array(json.dumps(result.summary))
    payload["config_json"] = np.array(json.dumps(config_to_dict(result.config)))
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
    return SimulationResult(**arrays, config=cfg, summary=summary)
