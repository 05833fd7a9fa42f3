"""Solver benchmark: real-time factor on one core, with the orbit error against a converged reference.

For each case the default solver settings (one setting for all cases, no per-case tuning) run 150
transient and then 64 timed revolutions from the static equilibrium. The reference is the same run at a
10× tighter tolerance and a 10× smaller maximum step. Orbit error: max |x − x_ref| of Disk 2 over the
timed window divided by the orbit size ptp(x_ref); radius error: relative error of the max Disk-2
radius. The baseline is the naive full FE model under scipy's RK45 (bench/naive.py), run in the same
process so the ratio is meaningful on a noisy machine.

Run: ``NUMBA_NUM_THREADS=1 python -m bench`` (or ``rotor-rig bench``); ``--quick`` shortens every run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rotor_rig.config import load_config
from rotor_rig.model import build_model
from rotor_rig.reduced_model import reduce_model
from rotor_rig.simulate import run_constant_speed, save_npz
from rotor_rig.solver.simulator import Simulator
from rotor_rig.speed import SpeedProfile

from .naive import full_model_rtf


@dataclass(frozen=True)
class Case:
    name: str
    speed_rpm: float
    overrides: tuple[str, ...] = ()
    whirl: bool = False


SIMULATE_RPM = 5200.0
SIMULATE_MAX_ADDED = 0.15  # issue 14: simulate adds at most 15 % to its integrator's time

CASES = (
    Case("5200 rpm nominal", 5200.0),
    Case("3750 rpm heavy rub near the critical", 3750.0),
    Case("6500 rpm oil whirl, e = 0.05 mm", 6500.0,
         ("disk1.eccentricity=5e-5", "disk2.eccentricity=5e-5"), whirl=True),
)


def _run(case: Case, transient_revs: int, revs: int, base: tuple[str | None, tuple[str, ...]],
         repeats: int = 1, **solver) -> dict:
    cfg = load_config(base[0], list(base[1]) + list(case.overrides))
    sim = Simulator(reduce_model(build_model(cfg)), SpeedProfile.constant(case.speed_rpm), **solver)
    t_rev = 60.0 / case.speed_rpm
    sim.advance(transient_revs * t_rev)
    best = np.inf
    x = y = None
    state = sim.snapshot()
    steps = 0
    for _ in range(repeats):
        sim.restore(state)
        s0 = sim.stats.steps
        wall = time.perf_counter()
        chunk = sim.advance(revs * t_rev)
        best = min(best, time.perf_counter() - wall)
        steps = sim.stats.steps - s0
        x, y = sim.node_xy(chunk, cfg.rub.node)
    return {"x": x, "y": y, "rtf": revs * t_rev / best, "steps_per_rev": steps / revs}


def subsynchronous_line(x: np.ndarray, speed_rpm: float, fs_hz: float) -> tuple[float, float]:
    """Order and amplitude (m) of the largest line between 0.3X and 0.7X (Hann window)."""
    w = np.hanning(len(x))
    amp = np.abs(np.fft.rfft((x - x.mean()) * w)) * 2 / w.sum()
    order = np.fft.rfftfreq(len(x), 1 / fs_hz) / (speed_rpm / 60.0)
    band = (order > 0.3) & (order < 0.7)
    k = np.argmax(np.where(band, amp, 0.0))
    return float(order[k]), float(amp[k])


def time_to_first_chunk() -> float:
    """Wall time of a fresh process from start to its first 10-ms chunk (numba cache warm)."""
    code = ("import time; t0 = time.perf_counter()\n"
            "from rotor_rig.config import load_config\nfrom rotor_rig.model import build_model\n"
            "from rotor_rig.reduced_model import reduce_model\n"
            "from rotor_rig.solver.simulator import Simulator\n"
            "from rotor_rig.speed import SpeedProfile\n"
            "s = Simulator(reduce_model(build_model(load_config())), SpeedProfile.constant(5200))\n"
            "s.advance(0.01); print(time.perf_counter() - t0)")
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)  # fills the cache
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
    return time.perf_counter() - t0


def simulate_overhead(cfg, quick: bool = False, repeats: int = 5) -> dict:
    """What `simulate` adds to its integrator's time: ``run_constant_speed`` plus ``save_npz`` at 5200 rpm
    (200 transient revolutions, 2 s recorded at the probe rate; 20 and 0.2 s ``quick``), best of
    ``repeats``, against the integrator's own wall time in the same run (``summary["wall_s"]``: the kernel
    calls and the loop around them)."""
    transient, duration = (20, 0.2) if quick else (200, 2.0)
    red = reduce_model(build_model(cfg))
    best = None
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(1 if quick else repeats):
            wall = time.perf_counter()
            result = run_constant_speed(cfg, SIMULATE_RPM, duration, transient, reduced=red)
            save_npz(result, Path(tmp) / f"run{k}.npz")  # a new file, as a user's run writes
            wall = time.perf_counter() - wall
            integrator = result.summary["wall_s"]
            if best is None or wall - integrator < best[0] - best[1]:
                best = (wall, integrator)
    wall, integrator = best
    return {"speed_rpm": SIMULATE_RPM, "transient_revs": transient, "duration_s": duration, "wall_s": wall,
            "integrator_s": integrator, "added_fraction": (wall - integrator) / integrator,
            "required_max_fraction": SIMULATE_MAX_ADDED}


def run(quick: bool = False, config: str | None = None, overrides: tuple[str, ...] = ()) -> dict:
    """Run every case on the base configuration (``config`` file plus ``overrides``); return the figures."""
    transient, revs = (60, 32) if quick else (150, 64)
    base = (config, tuple(overrides))
    cfg = load_config(config, list(overrides))
    defaults = {"rtol": cfg.solver.rtol, "steps_per_rev_min": cfg.solver.steps_per_rev_min,
                "method": cfg.solver.method}
    tight = {"rtol": defaults["rtol"] / 10, "steps_per_rev_min": defaults["steps_per_rev_min"] * 10}
    results = []
    for case in CASES:
        fast = _run(case, transient, revs, base, repeats=1 if quick else 3)
        ref = _run(case, transient, revs, base, **tight)
        size = float(np.ptp(ref["x"]))
        r_fast, r_ref = np.hypot(fast["x"], fast["y"]).max(), np.hypot(ref["x"], ref["y"]).max()
        r = {
            "case": case.name,
            "speed_rpm": case.speed_rpm,
            "rtf": fast["rtf"],
            "steps_per_rev": fast["steps_per_rev"],
            "orbit_error": float(np.abs(fast["x"] - ref["x"]).max() / size),
            "radius_error": float(abs(r_fast / r_ref - 1)),
            "reference_rtf": ref["rtf"],
        }
        if case.whirl:
            fs = cfg.solver.probe_rate_hz
            o, a = subsynchronous_line(fast["x"], case.speed_rpm, fs)
            o_ref, a_ref = subsynchronous_line(ref["x"], case.speed_rpm, fs)
            r.update(whirl_order=o, whirl_order_ref=o_ref, whirl_amplitude_error=abs(a / a_ref - 1))
        results.append(r)
    baseline = full_model_rtf(build_model(cfg), 5200.0, 0.005 if quick else 0.02)
    out = {
        "solver": defaults,
        "numba_threads": os.environ.get("NUMBA_NUM_THREADS", "unset"),
        "cases": results,
        "baseline": {"name": f"full FE model ({baseline['dof']} DOF), scipy RK45, 5200 rpm", **baseline},
        "speedup_vs_baseline_5200": results[0]["rtf"] / baseline["rtf"],
        "time_to_first_chunk_s": time_to_first_chunk(),
        "simulate_overhead": simulate_overhead(cfg, quick),
    }
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="rotor-rig bench", description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    ap.add_argument("--quick", action="store_true", help="shorter runs (for tests)")
    ap.add_argument("--config", default=None, help="base configuration TOML for every case")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="override of the base configuration (repeatable)")
    args = ap.parse_args(argv)
    res = run(quick=args.quick, config=args.config, overrides=tuple(args.overrides))
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    s = res["solver"]
    print(f"solver: {s['method']}, rtol {s['rtol']:g}, h_max = T_rev/{s['steps_per_rev_min']}, "
          f"NUMBA_NUM_THREADS={res['numba_threads']}")
    b = res["baseline"]
    print(f"baseline: {b['name']}: RTF {b['rtf']:.4f} ({b['steps_per_rev']:.0f} steps/rev)")
    print(f"{'case':40s} {'RTF':>7s} {'x baseline':>11s} {'steps/rev':>9s} {'orbit err':>10s} "
          f"{'radius err':>10s}")
    for r in res["cases"]:
        print(f"{r['case']:40s} {r['rtf']:7.1f} {r['rtf'] / b['rtf']:10.0f}x {r['steps_per_rev']:9.1f} "
              f"{r['orbit_error']:10.1e} {r['radius_error']:10.1e}")
        if "whirl_order" in r:
            print(f"{'':40s} sub-synchronous line {r['whirl_order']:.4f}X "
                  f"(reference {r['whirl_order_ref']:.4f}X), "
                  f"amplitude error {r['whirl_amplitude_error']:.1e}")
    print(f"fresh process to first 10-ms chunk (numba cache warm): {res['time_to_first_chunk_s']:.2f} s")
    o = res["simulate_overhead"]
    verdict = "meets" if o["added_fraction"] <= o["required_max_fraction"] else "MISSES"
    print(f"simulate at {o['speed_rpm']:g} rpm ({o['transient_revs']} transient revolutions, "
          f"{o['duration_s']:g} s recorded, .npz written): {o['wall_s']:.3f} s, its integrator "
          f"{o['integrator_s']:.3f} s: adds {100 * o['added_fraction']:.0f} %; {verdict} the "
          f"<= {100 * o['required_max_fraction']:.0f} % requirement")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
