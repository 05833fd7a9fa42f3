"""Diagnostics scenarios: rig runs with known conditions, simulated offline exactly as the rig would run them.

A `Scenario` names a model configuration (overrides of the shipped preset), a speed profile, the
instrumentation (`ProbeSetup`: noise, runout, seed, probes) and injected faults (keyphasor pulses not
delivered). `run_scenario` runs it with the simulator node's `RigRunner` in 10-ms chunks and yields per chunk
what the node publishes (`RigOutputs`: probe block, keyphasor instants, speed, ground truth);
`nodes/scenario_writer.py` turns them into the rig's messages and a bag.

`TruthRecorder` keeps, next to the published ground truth, what only the simulation knows: the noise-free
orbits of the four measurement planes on a shaft-phase grid, from which `TruthRecorder.truth` measures the
true sub-synchronous lines (oil whirl, subharmonics) and their orders (see `rotor_rig.scoring` for how they
are used). Everything here is ROS-free.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from .config import RigConfig, load_config
from .model import build_model
from .probes import ProbeSetup, Runout, default_probes, parse_probe
from .reduced_model import reduce_model
from .rig import RigOutputs, RigRunner, SpeedTrajectory
from .solver.simulator import Chunk, Simulator
from .speed import RPM, SpeedProfile

__all__ = ["SCENARIOS", "Scenario", "TruthRecorder", "by_name", "run_scenario"]

CHUNK_S = 0.01
PPR = 64  # phase-grid points per revolution of the truth orbit
LINE_WINDOW_REVS = 32  # truth line windows (revolutions) and their step
LINE_STEP_REVS = 8
LINE_BAND = (0.1, 0.9)  # |order| band searched for sub-synchronous lines
LINE_MIN_REL_1X = 0.05  # a truth line is at least this fraction of the 1X line ...
LINE_MIN_M = 1e-6  # ... and at least this amplitude (m)
SUBHARMONIC_DENOMINATORS = (2, 3, 4, 5)
FRACTION_TOL = 0.01
WHIRL_BAND = (0.35, 0.55)  # orders of an oil whirl (forward)
MAIN_LINE_REL = 0.5  # an episode's true lines: at least this fraction of its strongest


@dataclass(frozen=True)
class Scenario:
    """One diagnostics scenario.

    Attributes
    ----------
    name, description : str
    profile : str
        Speed profile text (``hold:RPM:S,ramp:RPM:RATE``, `SpeedProfile.parse`).
    overrides : tuple of (key, value)
        Configuration overrides of the shipped preset (``section.key``, as ``--set``).
    noise_m : float
        Probe white noise, standard deviation (m).
    runout_m, runout_phase_deg : tuple of float
        Track runout amplitudes per harmonic (m) and phases (deg), on every probe (`Runout`).
    seed : int
        Noise seed.
    probes : tuple of str
        ``NAME:NODE:ANGLE_DEG`` specs; empty for `default_probes`.
    drop_keyphasor : tuple of int
        0-based indices of keyphasor pulses that are not delivered (a missing pulse).
    expect : tuple of str
        Conditions the truth must show (a check of the scenario, not an input of the score): ``"rub"``,
        ``"full_annular"``, ``"oil_whirl"``, ``"subharmonic"``, ``"sensor_fault"``; empty: a clean run.
    expect_order : float or None
        Approximate order of the expected line (checked against the measured truth, within 0.02).
    score_from_s : float
        Start-up excluded from the score (the transient from the static equilibrium, the monitor's first
        revolutions): truth episodes ending before it are optional, alarms clearing before it ignored.
    long : bool
        A long run (only generated when asked for by name or with the whole suite).
    """

    name: str
    description: str
    profile: str
    overrides: tuple[tuple[str, Any], ...] = ()
    noise_m: float = 0.0
    runout_m: tuple[float, ...] = ()
    runout_phase_deg: tuple[float, ...] = ()
    seed: int = 0
    probes: tuple[str, ...] = ()
    drop_keyphasor: tuple[int, ...] = ()
    expect: tuple[str, ...] = ()
    expect_order: float | None = None
    score_from_s: float = 1.0
    long: bool = False

    def config(self) -> RigConfig:
        cfg = load_config()
        return cfg.with_overrides(dict(self.overrides)) if self.overrides else cfg

    def speed_profile(self) -> SpeedProfile:
        return SpeedProfile.parse(self.profile)

    def trajectory(self) -> SpeedTrajectory:
        """The profile as the run's one trajectory (sequence 1 from t = 0; mode ``hold`` for one speed)."""
        prof = self.speed_profile()
        mode = "hold" if len(prof.knots_t) <= 2 and np.ptp(prof.knots_omega) == 0 else "profile"
        return SpeedTrajectory(sequence=1, knots_t_s=tuple(float(t) for t in prof.knots_t),
                               knots_rpm=tuple(float(w / RPM) for w in prof.knots_omega), mode=mode,
                               mode_end_s=prof.duration_s, command="profile")

    def probe_setup(self, cfg: RigConfig) -> ProbeSetup:
        probes = tuple(parse_probe(s) for s in self.probes) if self.probes else default_probes(cfg)
        runout = Runout(tuple(self.runout_m), tuple(self.runout_phase_deg)) if self.runout_m else None
        return ProbeSetup(probes, float(self.noise_m), runout, False, int(self.seed))

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["overrides"] = {k: v for k, v in self.overrides}
        d["duration_s"] = self.speed_profile().duration_s
        return d


_E05 = (("disk1.eccentricity", 5e-5), ("disk2.eccentricity", 5e-5))
_E10 = (("disk1.eccentricity", 1e-4), ("disk2.eccentricity", 1e-4))

SCENARIOS: tuple[Scenario, ...] = (
    Scenario("clean_2000", "default model at 2000 rpm: P1, no rub", "hold:2000:8"),
    Scenario("clean_4500", "default model at 4500 rpm, above the critical: no rub (orbit 0.35 of 0.45 mm)",
             "hold:4500:8"),
    Scenario("clean_6000", "default model at 6000 rpm: P1, no rub", "hold:6000:8"),
    Scenario("rub_light_4500", "light partial rub: 4500 rpm, stator gap 0.343 mm just inside the 0.348-mm "
             "orbit", "hold:4500:8", overrides=(("rub.clearance", 0.343e-3),), expect=("rub",)),
    Scenario("rub_heavy_4500", "heavy partial rub: 4500 rpm, stator gap 0.30 mm (contact over 2/3 of "
             "each revolution)", "hold:4500:8", overrides=(("rub.clearance", 0.30e-3),), expect=("rub",)),
    Scenario("rub_full_3750", "full annular rub near the critical: default model at 3750 rpm",
             "hold:3750:6", expect=("rub", "full_annular")),
    Scenario("whirl_6500", "oil whirl: 6500 rpm, e = 0.05 mm (above the 5920-rpm threshold)", "hold:6500:10",
             overrides=_E05, expect=("oil_whirl",), expect_order=0.4687),
    Scenario("subharmonic_6000", "period-2, 0.5X: 6000 rpm, e = 0.05 mm", "hold:6000:10", overrides=_E05,
             expect=("subharmonic",), expect_order=0.5),
    Scenario("runup_rub", "run-up 2500 -> 5000 rpm at 250 rpm/s through the critical, default model (rubs "
             "from about 3400 rpm)", "hold:2500:1,ramp:5000:250,hold:5000:2", expect=("rub",)),
    Scenario("runup_clean", "run-up 2500 -> 5000 rpm at 250 rpm/s through the critical, e = 0.1 mm (no rub)",
             "hold:2500:1,ramp:5000:250,hold:5000:2", overrides=_E10),
    Scenario("noise_2um_4500", "clean 4500 rpm with 2 um rms probe noise", "hold:4500:8", noise_m=2e-6,
             seed=11),
    Scenario("noise_8um_4500", "clean 4500 rpm with 8 um rms probe noise", "hold:4500:8", noise_m=8e-6,
             seed=12),
    Scenario("runout_2000", "clean 2000 rpm with electrical runout 10 um 1X + 5 um 2X on every probe",
             "hold:2000:8", runout_m=(10e-6, 5e-6), runout_phase_deg=(30.0, 110.0)),
    Scenario("missing_keyphasor_4500", "clean 4500 rpm, keyphasor pulse 300 not delivered", "hold:4500:8",
             drop_keyphasor=(300,), expect=("sensor_fault",)),
    Scenario("long_clean_noisy_5200", "10 minutes at 5200 rpm (the reference point, no rub) with 5 um rms "
             "noise, disk probes only at 12.8 kHz (false-alarm run)", "hold:5200:600",
             overrides=(("solver.probe_rate_hz", 12800.0),), noise_m=5e-6, seed=21,
             probes=("disk1_x:8:135", "disk1_y:8:45", "disk2_x:14:135", "disk2_y:14:45"), long=True),
)


def by_name(name: str) -> Scenario:
    for s in SCENARIOS:
        if s.name == name:
            return s
    raise KeyError(f"no scenario {name!r}; known: {', '.join(s.name for s in SCENARIOS)}")


def run_scenario(sc: Scenario, truth: TruthRecorder | None = None) -> Iterator[RigOutputs]:
    """Simulate ``sc`` chunk by chunk as the simulator node does (`RigRunner`, `chunk_outputs`); the keyphasor
    pulses of ``sc.drop_keyphasor`` are left out (``truth`` records them)."""
    cfg = sc.config()
    profile = sc.speed_profile()
    runner = RigRunner(reduce_model(build_model(cfg)), sc.probe_setup(cfg), cfg, chunk_s=CHUNK_S,
                       lookahead_chunks=1)
    runner.start(sc.trajectory(), profile)  # the parsed profile itself: its knots are exact in rad/s
    drops = set(sc.drop_keyphasor)
    n_kp = 0
    for _ in range(int(round(profile.duration_s / CHUNK_S))):
        runner.compute()
        _, out = runner.pop()
        if out.block is None:
            continue
        kp = out.keyphasor_s
        keep = np.array([i not in drops for i in n_kp + np.arange(len(kp))], dtype=bool)
        n_kp += len(kp)
        if truth is not None:
            truth.add(runner.sim, runner.last_chunk, np.asarray(kp[~keep]))
        yield replace(out, keyphasor_s=np.asarray(kp[keep]))


class TruthRecorder:
    """Ground truth of a scenario run: rub contact per chunk and the noise-free orbits of the four measurement
    planes (both bearings, both disks) in shaft phase."""

    def __init__(self, sc: Scenario) -> None:
        self.sc = sc
        self.cfg = sc.config()
        b = self.cfg.bearing.nodes
        self.planes = {"brg1": int(b[0]), "brg2": int(b[1]), "disk1": int(self.cfg.disk1.node),
                       "disk2": int(self.cfg.disk2.node)}
        self.chunk_t: list[float] = []
        self.chunk_contact: list[bool] = []
        self._ph: list[np.ndarray] = []
        self._t: list[np.ndarray] = []
        self._xy: dict[str, list[np.ndarray]] = {k: [] for k in self.planes}
        self._rev_contact: dict[int, list[int]] = {}
        self.dropped: list[float] = []
        self._grid_cache: tuple | None = None

    def add(self, sim: Simulator, chunk: Chunk, dropped_keyphasor_s: np.ndarray) -> None:
        """Record ``chunk``, just computed by ``sim``, and the keyphasor pulses left out of it (s)."""
        for k, node in self.planes.items():
            x, y = sim.node_xy(chunk, node)
            self._xy[k].append(np.asarray(x) + 1j * np.asarray(y))
        self._ph.append(np.asarray(chunk.phase_rad, dtype=float))
        self._t.append(np.asarray(chunk.t_s, dtype=float))
        c = np.asarray(sim.contact(chunk).in_contact, dtype=bool)
        self.chunk_t.append(float(chunk.t_s[-1]))
        self.chunk_contact.append(bool(c.any()))
        rev = np.floor(np.asarray(chunk.phase_rad) / (2 * np.pi)).astype(int)
        for r in np.unique(rev):
            m = rev == r
            acc = self._rev_contact.setdefault(int(r), [0, 0])
            acc[0] += int(c[m].sum())
            acc[1] += int(m.sum())
        self.dropped.extend(float(t) for t in dropped_keyphasor_s)
        self._grid_cache = None

    # -- the measured truth ----------------------------------------------------------------------------

    def _grid(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Times and orbits x + i y per plane on the phase grid of `PPR` points per revolution."""
        if self._grid_cache is None:
            ph = np.concatenate(self._ph)
            t = np.concatenate(self._t)
            k0 = int(np.ceil(ph[0] / (2 * np.pi)))
            k1 = int(np.floor(ph[-1] / (2 * np.pi)))
            g = 2 * np.pi * np.arange(k0 * PPR, k1 * PPR) / PPR
            zs = {}
            for k, parts in self._xy.items():
                z = np.concatenate(parts)
                zs[k] = np.interp(g, ph, z.real) + 1j * np.interp(g, ph, z.imag)
            self._grid_cache = (np.interp(g, ph, t), zs)
        return self._grid_cache

    def contact_fraction(self, from_s: float) -> dict[str, float]:
        """Per-revolution contact fraction (samples in contact / samples) after ``from_s``: mean, min, max."""
        t = np.concatenate(self._t)
        ph = np.concatenate(self._ph)
        r_from = int(np.floor(np.interp(from_s, t, ph) / (2 * np.pi))) + 1
        fr = [a / n for r, (a, n) in sorted(self._rev_contact.items()) if r >= r_from and n > PPR // 4]
        fr = fr[:-1] if len(fr) > 1 else fr  # the last revolution is incomplete
        if not fr:
            return {"mean": 0.0, "min": 0.0, "max": 0.0}
        return {"mean": float(np.mean(fr)), "min": float(np.min(fr)), "max": float(np.max(fr))}

    @staticmethod
    def _spectrum(z: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
        n = len(z)
        win = np.hanning(n)
        a = np.abs(np.fft.fft((z - z.mean()) * win)) / win.sum()
        orders = np.fft.fftfreq(n, d=1.0 / PPR)
        a1 = float(a[int(np.argmin(np.abs(orders - 1.0)))])
        band = (np.abs(orders) >= LINE_BAND[0]) & (np.abs(orders) <= LINE_BAND[1])
        floor = max(LINE_MIN_REL_1X * a1, LINE_MIN_M)
        ab = np.where(band, a, 0.0)
        peaks = [k for k in np.flatnonzero(ab >= floor) if ab[k] >= a[k - 1] and ab[k] >= a[(k + 1) % n]]
        peaks.sort(key=lambda k: -ab[k])
        return a, orders, a1, np.asarray(peaks, dtype=int)

    def line_windows(self) -> list[dict[str, Any]]:
        """Per window of `LINE_WINDOW_REVS` revolutions (step `LINE_STEP_REVS`): the strongest sub-synchronous
        line (|order| in `LINE_BAND`, above the truth floor) relative to 1X over the planes, or none."""
        tg, zs = self._grid()
        n = LINE_WINDOW_REVS * PPR
        out = []
        for i in range(0, len(tg) - n + 1, LINE_STEP_REVS * PPR):
            best = {"t_start_s": float(tg[i]), "t_end_s": float(tg[i + n - 1]), "order": float("nan"),
                    "amplitude_m": 0.0, "rel_1x": 0.0, "plane": ""}
            for plane, z in zs.items():
                a, orders, a1, peaks = self._spectrum(z[i:i + n])
                if len(peaks) and a[peaks[0]] / max(a1, 1e-300) > best["rel_1x"]:
                    k = int(peaks[0])
                    best.update(order=_interp_order(a, orders, k), amplitude_m=float(a[k]),
                                rel_1x=float(a[k] / max(a1, 1e-300)), plane=plane)
            out.append(best)
        return out

    def _lines(self, t_from: float, t_to: float) -> tuple[str, list[float]]:
        """Over [t_from, t_to], in one long window per plane (Hann, Gaussian peak interpolation): the kind of
        the strongest line relative to 1X, and the main lines (each at least `MAIN_LINE_REL` of its plane's
        strongest) of every plane."""
        tg, zs = self._grid()
        m = (tg >= t_from) & (tg <= t_to)
        n = (int(m.sum()) // PPR) * PPR
        best, kind, orders_all = 0.0, None, []
        for z in zs.values():
            a, orders, a1, peaks = self._spectrum(z[m][:n])
            if not len(peaks):
                continue
            top = a[peaks[0]]
            for k in peaks:
                if a[k] >= MAIN_LINE_REL * top:
                    o = _interp_order(a, orders, int(k))
                    if not any(abs(o - q) < 2.0 / (n / PPR) for q in orders_all):
                        orders_all.append(o)
            if top / max(a1, 1e-300) > best:
                best, kind = top / max(a1, 1e-300), _line_kind(_interp_order(a, orders, int(peaks[0])))
        return kind or "", orders_all

    def line_episodes(self, min_windows: int = 3) -> list[dict[str, Any]]:
        """Runs of truth windows with a line: its true lines measured over the run (`_lines`), the kind from
        the strongest (`_line_kind`); the onset is the end of the first window; ``required`` when the run
        spans at least ``min_windows`` windows."""
        wins = self.line_windows()
        runs: list[list[dict[str, Any]]] = []
        prev = False
        for w in wins:
            has = bool(np.isfinite(w["order"]))
            if has and prev:
                runs[-1].append(w)
            elif has:
                runs.append([w])
            prev = has
        eps = []
        for cur in runs:
            t_from, t_to = cur[0]["t_start_s"], cur[-1]["t_end_s"]
            kind, orders = self._lines(t_from, t_to)
            if not orders:
                kind, orders = _line_kind(cur[0]["order"]), [cur[0]["order"]]
            eps.append({"condition": kind, "onset_s": cur[0]["t_end_s"], "end_s": t_to, "order": orders[0],
                        "orders": orders, "planes": sorted({w["plane"] for w in cur}),
                        "max_rel_1x": float(max(w["rel_1x"] for w in cur)), "windows": len(cur),
                        "required": len(cur) >= min_windows})
        return eps

    def truth(self) -> dict[str, Any]:
        """The scenario's truth as scenario.json stores it."""
        sc = self.sc
        from .scoring import rub_episodes  # local: scoring imports nothing from here

        t = np.asarray(self.chunk_t)
        rpm = float(np.median([self.sc.speed_profile().omega(tt) / RPM for tt in t[:: max(1, len(t) // 50)]]))
        eps = rub_episodes(t, np.asarray(self.chunk_contact), _rpm_fn(sc), chunk_s=CHUNK_S)
        cf = self.contact_fraction(sc.score_from_s)
        lines = self.line_episodes()
        sensor = [{"condition": "sensor_fault", "probe": "keyphasor", "onset_s": d, "end_s": d,
                   "required": True} for d in self.dropped]
        found = set()
        if any(e.required and e.end_s >= sc.score_from_s for e in eps):
            found.add("rub")
        if cf["min"] > 0.99:
            found.add("full_annular")
        found |= {e["condition"] for e in lines if e["required"] and e["end_s"] >= sc.score_from_s
                  and e["condition"] != "line_transient"}
        if sensor:
            found.add("sensor_fault")
        checks = {c: c in found for c in sc.expect}
        unexpected = sorted(found - set(sc.expect) - {"full_annular"})
        order_ok = None
        if sc.expect_order is not None:
            os_ = [o for e in lines if e["required"] for o in e["orders"]]
            order_ok = any(abs(abs(o) - sc.expect_order) < 0.02 for o in os_)
        return {"median_rpm": rpm, "contact_fraction_per_rev": cf, "rub_episodes": [e.to_dict() for e in eps],
                "line_episodes": lines, "sensor_episodes": sensor, "conditions": sorted(found),
                "expect_met": checks, "unexpected": unexpected, "expect_order_met": order_ok}


def _interp_order(a: np.ndarray, orders: np.ndarray, k: int) -> float:
    """Order of the spectral peak at bin k, Gaussian (log-parabolic) interpolation between its neighbours."""
    n = len(a)
    la, lb, lc = (np.log(max(a[(k + d) % n], 1e-300)) for d in (-1, 0, 1))
    den = la - 2 * lb + lc
    delta = 0.5 * (la - lc) / den if den != 0 else 0.0
    return float(orders[k] + np.clip(delta, -0.5, 0.5) * (orders[1] - orders[0]))


def _line_kind(order: float) -> str:
    """``subharmonic`` within `FRACTION_TOL` of p/q (q <= 5), ``oil_whirl`` a forward line in `WHIRL_BAND`,
    else ``line_transient`` (e.g. a free vibration at a natural frequency after a jump)."""
    o = abs(order)
    for q in SUBHARMONIC_DENOMINATORS:
        for p in range(1, q):
            if abs(o - p / q) < FRACTION_TOL:
                return "subharmonic"
    return "oil_whirl" if order > 0 and WHIRL_BAND[0] <= o <= WHIRL_BAND[1] else "line_transient"


def _rpm_fn(sc: Scenario):
    prof = sc.speed_profile()
    return lambda t: np.asarray(prof.omega(np.asarray(t, dtype=float))) / RPM
