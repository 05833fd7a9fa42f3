"""Diagnostics scenarios: rig runs with known conditions, simulated offline exactly as the rig would run them.

A `Scenario` names a model configuration (overrides of the shipped preset), a speed profile, the
instrumentation (`ProbeSetup`: noise, runout, seed, probes), machine faults scheduled in time (``faults``, the
text form of `rotor_rig.faults`: ``T:KEY=VALUE[/RAMP_S],...``) and injected sensor faults (keyphasor pulses
not delivered). `run_scenario` runs it with the simulator node's `RigRunner` in 10-ms chunks and yields per
chunk what the node publishes (`RigOutputs`: probe block, keyphasor instants, speed, ground truth);
`nodes/scenario_writer.py` turns them into the rig's messages and a bag.

`TruthRecorder` keeps, next to the published ground truth, what only the simulation knows: the noise-free
orbits of the four measurement planes on a shaft-phase grid, from which `TruthRecorder.truth` measures the
true sub-synchronous lines (oil whirl, subharmonics) and their orders (see `rotor_rig.scoring` for how they
are used), and labels each fault episode from the simulation (`TruthRecorder.fault_episodes`): an
unbalance change at each change of an unbalance vector in force, a preload while a journal preload is in
force, a crack while a crack is open in the model (on a speed sweep, from the entry into the 2X peak that
the noise-free orbits show). Everything here is ROS-free.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from .config import RigConfig, load_config
from .faults import FaultSchedule, parse_faults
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
STEADY_REL = 0.01  # a crack episode over which the set speed varies more than this is a sweep
PEAK_BAND = (0.8, 1.2)  # a crack's 2X peak on a sweep: within this of the model's 2X critical
RAMP_JOIN_S = 0.0025  # parameter changes closer than this are one change (a ramp's staircase)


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
    faults : str
        Fault schedule, the text form of ``--faults`` (`rotor_rig.faults.parse_faults`); "" for none.
    expect : tuple of str
        Conditions the truth must show (a check of the scenario, not an input of the score): ``"rub"``,
        ``"full_annular"``, ``"oil_whirl"``, ``"subharmonic"``, ``"sensor_fault"``, ``"unbalance_change"``,
        ``"preload"``, ``"crack"``; empty: a clean run.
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
    faults: str = ""
    expect: tuple[str, ...] = ()
    expect_order: float | None = None
    score_from_s: float = 1.0
    long: bool = False

    def config(self) -> RigConfig:
        cfg = load_config()
        return cfg.with_overrides(dict(self.overrides)) if self.overrides else cfg

    def speed_profile(self) -> SpeedProfile:
        return SpeedProfile.parse(self.profile)

    def fault_schedule(self) -> FaultSchedule:
        """The scenario's fault schedule (checked against its configuration)."""
        sched = parse_faults(self.faults, where=f"scenario {self.name} faults") if self.faults else (
            FaultSchedule.empty())
        sched.check(self.config())
        return sched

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
_FLEX = (("stator.mass", 2.0), ("stator.stiffness", 2e6), ("stator.damping", 100.0), ("rub.stiffness", 1e9))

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
    # Faults (MODEL.md §16), each scheduled after a steady start, with 1 um rms probe noise. Unbalance change,
    # preload and crack on the lightly unbalanced machine (e = 0.05 mm), whose film is nearly linear so that a
    # crack's 2X is not buried under the film's own; rubs on the default machine (e = 0.5 mm).
    Scenario("unbalance_small_3000", "unbalance change: Disk-2 eccentricity 0.05 -> 0.10 mm at 4 s, "
             "3000 rpm, e = 0.05 mm", "hold:3000:8", overrides=_E05, faults="4:disk2.eccentricity=1.0e-4",
             noise_m=1e-6, seed=31, expect=("unbalance_change",)),
    Scenario("unbalance_large_3000", "unbalance change (blade loss): Disk-2 eccentricity 0.05 -> 0.15 mm at "
             "4 s, 3000 rpm", "hold:3000:8", overrides=_E05, faults="4:disk2.eccentricity=1.5e-4",
             noise_m=1e-6, seed=32, expect=("unbalance_change",)),
    Scenario("preload_light_3000", "radial preload 60 N at bearing 1 (+x) from 4 s, 3000 rpm, e = 0.05 mm",
             "hold:3000:8", overrides=_E05, faults="4:bearing1.preload_n=60", noise_m=1e-6, seed=33,
             expect=("preload",)),
    Scenario("preload_heavy_3000", "radial preload 150 N at both bearings (+x) from 4 s, 3000 rpm",
             "hold:3000:8", overrides=_E05, faults="4:bearing1.preload_n=150,4:bearing2.preload_n=150",
             noise_m=1e-6, seed=34, expect=("preload",)),
    Scenario("crack_growth_light_2000", "breathing crack at element 5 growing to a stiffness loss of 0.15 "
             "over 1 s from 4 s, 2000 rpm, e = 0.05 mm", "hold:2000:8",
             overrides=(*_E05, ("crack.element", 5)), faults="4:crack.stiffness_loss=0.15/1", noise_m=1e-6,
             seed=35, expect=("crack",)),
    Scenario("crack_growth_heavy_2000", "breathing crack at element 5 growing to a stiffness loss of 0.3 "
             "over 1 s from 4 s, 2000 rpm", "hold:2000:8", overrides=(*_E05, ("crack.element", 5)),
             faults="4:crack.stiffness_loss=0.3/1", noise_m=1e-6, seed=36, expect=("crack",)),
    Scenario("crack_runup_light", "run-up 700 -> 3000 rpm at 200 rpm/s through half the first critical "
             "(about 1800 rpm), crack at element 5, stiffness loss 0.15, e = 0.05 mm",
             "hold:700:1,ramp:3000:200,hold:3000:1",
             overrides=(*_E05, ("crack.element", 5), ("crack.stiffness_loss", 0.15)), noise_m=1e-6, seed=37,
             expect=("crack",)),
    Scenario("crack_runup_heavy", "the same run-up, stiffness loss 0.3",
             "hold:700:1,ramp:3000:200,hold:3000:1",
             overrides=(*_E05, ("crack.element", 5), ("crack.stiffness_loss", 0.3)), noise_m=1e-6, seed=38,
             expect=("crack",)),
    Scenario("runup_clean_low", "the crack run-ups without a crack: 700 -> 3000 rpm, e = 0.05 mm (the 2X "
             "resonance of the film alone)", "hold:700:1,ramp:3000:200,hold:3000:1", overrides=_E05,
             noise_m=1e-6, seed=39),
    Scenario("rub_offset_light_2000", "partial rub against an offset stator: stator moved 0.42 mm to -x "
             "over 0.5 s from 4 s, 2000 rpm, default model", "hold:2000:8",
             faults="4:stator.offset_x=-0.42e-3/0.5", noise_m=1e-6, seed=40, expect=("rub",)),
    Scenario("rub_offset_heavy_2000", "partial rub against an offset stator moved 0.50 mm to -x",
             "hold:2000:8", faults="4:stator.offset_x=-0.50e-3/0.5", noise_m=1e-6, seed=41, expect=("rub",)),
    Scenario("rub_flexible_light_2000", "rub against a flexible stator ring (2 kg on 2e6 N/m, 100 N s/m, "
             "contact stiffness 1e9 N/m^1.5) moved 0.42 mm to -x from 4 s, 2000 rpm", "hold:2000:8",
             overrides=_FLEX, faults="4:stator.offset_x=-0.42e-3/0.5", noise_m=1e-6, seed=42,
             expect=("rub",)),
    Scenario("rub_flexible_heavy_2000", "rub against the flexible stator ring moved 0.50 mm to -x",
             "hold:2000:8", overrides=_FLEX, faults="4:stator.offset_x=-0.50e-3/0.5", noise_m=1e-6, seed=43,
             expect=("rub",)),
    Scenario("gap_closure_light_4500", "gap closure (thermal growth): stator gap 0.45 -> 0.31 mm over 1 s "
             "from 4 s, 4500 rpm (orbit 0.35 mm), contact stiffness 1e9 N/m^1.5", "hold:4500:8",
             overrides=(("rub.stiffness", 1e9),), faults="4:rub.clearance=0.31e-3/1", noise_m=1e-6, seed=44,
             expect=("rub",)),
    Scenario("gap_closure_heavy_4500", "gap closure 0.45 -> 0.28 mm over 1 s from 4 s, 4500 rpm",
             "hold:4500:8", overrides=(("rub.stiffness", 1e9),), faults="4:rub.clearance=0.28e-3/1",
             noise_m=1e-6, seed=45, expect=("rub",)),
    Scenario("unb_then_preload_light", "unbalance change (Disk 2 0.05 -> 0.10 mm) at 3 s, then a "
             "60-N preload at bearing 1 from 6 s, 3000 rpm, e = 0.05 mm", "hold:3000:9", overrides=_E05,
             faults="3:disk2.eccentricity=1.0e-4,6:bearing1.preload_n=60", noise_m=1e-6, seed=46,
             expect=("unbalance_change", "preload")),
    Scenario("unb_then_preload_heavy", "unbalance change (Disk 2 0.05 -> 0.15 mm) at 3 s, then "
             "150-N preloads at both bearings from 6 s", "hold:3000:9", overrides=_E05,
             faults="3:disk2.eccentricity=1.5e-4,6:bearing1.preload_n=150,6:bearing2.preload_n=150",
             noise_m=1e-6, seed=47, expect=("unbalance_change", "preload")),
    Scenario("crack_then_unbalance_light", "crack growth (element 5, to 0.15 over 1 s from 3 s), then an "
             "unbalance change (Disk 2 0.05 -> 0.10 mm) at 6 s, 2000 rpm, e = 0.05 mm", "hold:2000:9",
             overrides=(*_E05, ("crack.element", 5)),
             faults="3:crack.stiffness_loss=0.15/1,6:disk2.eccentricity=1.0e-4", noise_m=1e-6, seed=48,
             expect=("crack", "unbalance_change")),
    Scenario("crack_then_unbalance_heavy", "crack growth to 0.3, then Disk 2 0.05 -> 0.15 mm at 6 s",
             "hold:2000:9", overrides=(*_E05, ("crack.element", 5)),
             faults="3:crack.stiffness_loss=0.3/1,6:disk2.eccentricity=1.5e-4", noise_m=1e-6, seed=49,
             expect=("crack", "unbalance_change")),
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
    # The parsed profile itself: its knots are exact in rad/s.
    runner.start(sc.trajectory(), profile, faults=sc.fault_schedule())
    if truth is not None:
        truth.schedule = runner.faults  # the schedule in force, as the simulation applied it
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
        self.schedule = sc.fault_schedule()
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

    # -- the fault episodes --------------------------------------------------------------------------

    def _parameters_in_force(self) -> list[tuple[float, Any]]:
        """(time, ForceParameters) from the run's start: each change the schedule in force made."""
        sched, cfg = self.schedule, self.cfg
        return [(0.0, sched.parameters_at(cfg, 0.0))] + [(t, p) for t, p in sched.changes(cfg) if t > 0.0]

    def _spans(self, present: Any, t_end: float) -> list[tuple[float, float]]:
        """Intervals [on, off] over which ``present(params)`` holds for the parameters in force."""
        spans: list[list[float]] = []
        for t, params in self._parameters_in_force():
            on = bool(present(params))
            if on and (not spans or spans[-1][1] < t):
                spans.append([t, t_end])
            elif not on and spans and spans[-1][1] == t_end and spans[-1][0] <= t:
                spans[-1][1] = t
        return [(a, b) for a, b in spans if b > a]

    def _revolution_2x(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Per revolution of the truth grid: its start time and, per plane, the semi-major axis of the 2X
        ellipse of the noise-free orbit (m): |forward 2X| + |backward 2X|."""
        tg, zs = self._grid()
        n = len(tg) // PPR
        out = {}
        for plane, z in zs.items():
            c = np.fft.fft(z[:n * PPR].reshape(n, PPR), axis=1) / PPR
            out[plane] = np.abs(c[:, 2]) + np.abs(c[:, -2])
        return tg[:n * PPR:PPR], out

    def _peak_entry(self, t_from: float, t_to: float) -> tuple[float, str, float] | None:
        """On a speed sweep over [t_from, t_to]: the entry into the half-power band of the 2X peak of the
        noise-free orbits near the simulated model's 2X critical (`PEAK_BAND` around the speed where 2X
        meets its lowest lightly damped lateral mode): its time, plane and amplitude, from the plane where
        that peak is largest (a maximum inside the band, not at its edge); None when there is none."""
        from .diagnostics.design import mode_crossing_rpm  # local: the design search is a few mode solutions

        crit = mode_crossing_rpm(self.cfg, 2.0, (300.0, 6000.0))
        if crit is None:
            return None
        t_rev, a2 = self._revolution_2x()
        rpm = np.asarray(self.sc.speed_profile().omega(t_rev), dtype=float) / RPM
        sweep = (t_rev >= t_from) & (t_rev <= t_to)
        band = sweep & (rpm >= PEAK_BAND[0] * crit) & (rpm <= PEAK_BAND[1] * crit)
        if not band.any():
            return None
        best: tuple[float, str, float] | None = None
        idx = np.flatnonzero(band)
        for plane, a in a2.items():
            j = int(np.argmax(a[band]))
            if j in (0, len(idx) - 1):
                continue  # largest at an edge of the band: a 2X that grows or falls there, no peak
            k = int(idx[j])
            below = np.flatnonzero(sweep[:k] & (a[:k] < a[k] / np.sqrt(2.0)))
            i = int(below[-1]) + 1 if len(below) else int(np.flatnonzero(sweep)[0])
            if best is None or a[k] > best[2]:
                best = (float(t_rev[i]), plane, float(a[k]))
        return best

    def _sweep_end(self, t_from: float, t_to: float) -> float | None:
        """The last instant in [t_from, t_to] where the set speed still changes (the end of the last ramp),
        or None when it stays within `STEADY_REL` (a steady run)."""
        prof = self.sc.speed_profile()
        tt = np.linspace(t_from, t_to, 400)
        w = np.asarray(prof.omega(tt), dtype=float)
        if np.ptp(w) <= STEADY_REL * max(float(np.max(w)), 1e-9):
            return None
        moving = np.flatnonzero(np.abs(np.diff(w)) > 1e-9 * np.max(w))
        return float(tt[moving[-1] + 1])

    def fault_episodes(self) -> list[dict[str, Any]]:
        """The fault episodes of the run, from the parameters the simulation had in force (the schedule it
        applied, `RigRunner.faults`) and, for a crack on a sweep, from its noise-free orbits.

        * ``unbalance_change``: each change of an unbalance vector (m e, phase) in force, over [first, last]
          change of a ramp's staircase (an instant for a step);
        * ``preload``: while a journal preload is in force;
        * ``crack``: while the model has a crack with a stiffness loss in force; over a speed sweep it
          begins at the entry into the half-power band of the 2X peak (the crack's 2X resonance near half
          the first critical), and ``deadline_s`` is the end of the sweep, by which it must be found.

        Each is required when it ends after ``score_from_s``.
        """
        t_end = float(self.chunk_t[-1]) if self.chunk_t else 0.0
        sc, eps = self.sc, []
        changes: list[list[float]] = []
        steps = self._parameters_in_force()
        for (_, p0), (t1, p1) in zip(steps, steps[1:], strict=False):
            if _unbalance_vectors(p0) != _unbalance_vectors(p1):
                if changes and t1 - changes[-1][1] <= RAMP_JOIN_S:
                    changes[-1][1] = t1
                else:
                    changes.append([t1, t1])
        for a, b in changes:
            eps.append({"condition": "unbalance_change", "onset_s": a, "end_s": b})
        for a, b in self._spans(lambda p: any(fx or fy for fx, fy in p.preloads_n), t_end):
            eps.append({"condition": "preload", "onset_s": a, "end_s": b})
        if self.cfg.crack.element > 0:
            for a, b in self._spans(lambda p: p.crack_loss > 0.0, t_end):
                end_sweep = self._sweep_end(a, b)
                if end_sweep is None:
                    eps.append({"condition": "crack", "onset_s": a, "end_s": b})
                    continue
                entry = self._peak_entry(a, end_sweep)
                if entry is not None:
                    eps.append({"condition": "crack", "onset_s": entry[0], "end_s": b,
                                "deadline_s": end_sweep, "plane": entry[1], "peak_2x_m": entry[2]})
        for e in eps:
            e["required"] = bool(e["end_s"] >= sc.score_from_s)
        return sorted(eps, key=lambda e: (e["onset_s"], e["condition"]))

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
        faults = self.fault_episodes()
        found |= {e["condition"] for e in faults if e["required"]}
        checks = {c: c in found for c in sc.expect}
        unexpected = sorted(found - set(sc.expect) - {"full_annular"})
        order_ok = None
        if sc.expect_order is not None:
            os_ = [o for e in lines if e["required"] for o in e["orders"]]
            order_ok = any(abs(abs(o) - sc.expect_order) < 0.02 for o in os_)
        return {"median_rpm": rpm, "contact_fraction_per_rev": cf, "rub_episodes": [e.to_dict() for e in eps],
                "line_episodes": lines, "sensor_episodes": sensor, "fault_episodes": faults,
                "faults_in_force": self.schedule.text(), "conditions": sorted(found),
                "expect_met": checks, "unexpected": unexpected, "expect_order_met": order_ok}


def _unbalance_vectors(params: Any) -> list[tuple[float, float]]:
    """The unbalances of a `ForceParameters` as (m e, phase) pairs."""
    return [(u.moment, u.phase_rad) for u in params.unbalances]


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
