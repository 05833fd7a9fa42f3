"""Fault benchmark: what the fault models (MODEL.md §16) cost the solver, as a real-time-factor ratio.

At 5200 rpm, default solver settings, the nominal rotor against the same rotor with a breathing crack
(element 8, next to Disk 1, β = 0.2) and a flexible stator (a 2-kg ring on 5e7 N/m and 200 N s/m: 796 Hz,
ζ = 1 %), and each of the two alone to tell their shares apart. Each case runs 150 transient revolutions
from the static equilibrium, then 64 timed ones from a snapshot; the cases are timed in turn, round after
round, each round starting with the next case, in this process (best of the rounds), so a busy shared host
slows them alike and the ratio to the nominal case is what the figure is. Each run is timed on the wall
clock (RTF) and on the thread's CPU clock ("CPU RTF": simulated seconds per CPU second): on a host with
more runnable processes than cores the wall clock also counts the time spent waiting for a core, the CPU
clock only the work, so its ratio is the steadier one there; on a quiet host the two agree. The issue's
requirement: crack and flexible stator together cost at most 20 % of the RTF (ratio ≥ 0.8).

Run: ``NUMBA_NUM_THREADS=1 python -m bench faults`` (``--quick``: shorter runs, one round).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import dataclass

import numpy as np

from rotor_rig.config import load_config
from rotor_rig.model import build_model
from rotor_rig.reduced_model import reduce_model
from rotor_rig.solver.simulator import SimState, Simulator
from rotor_rig.speed import SpeedProfile

SPEED_RPM = 5200.0
REQUIRED_RATIO = 0.8
CRACK = ("crack.element=8", "crack.stiffness_loss=0.2")
STATOR = ("stator.mass=2", "stator.stiffness=5e7", "stator.damping=200")


@dataclass(frozen=True)
class Case:
    name: str
    overrides: tuple[str, ...] = ()


CASES = (
    Case("nominal"),
    Case("crack (element 8, beta 0.2)", CRACK),
    Case("flexible stator (2 kg, 5e7 N/m)", STATOR),
    Case("crack + flexible stator", CRACK + STATOR),
)


def _prepared(case: Case, transient_revs: int) -> tuple[Simulator, SimState]:
    sim = Simulator(reduce_model(build_model(load_config(overrides=list(case.overrides)))),
                    SpeedProfile.constant(SPEED_RPM))
    sim.advance(transient_revs * 60.0 / SPEED_RPM)
    return sim, sim.snapshot()


def run(quick: bool = False) -> dict:
    """Time every case; return the figures, RTF ratios against the nominal case included."""
    transient, revs, rounds = (60, 32, 1) if quick else (150, 64, 15)
    prepared = [_prepared(c, transient) for c in CASES]
    duration = revs * 60.0 / SPEED_RPM
    walls = np.empty((rounds, len(CASES)))
    cpus = np.empty((rounds, len(CASES)))
    work = [(0, 0)] * len(CASES)
    for k in range(rounds):
        # Each round starts with another case, so that no case always runs first (after the Python work
        # between rounds) or right after the same other case.
        for i in np.roll(np.arange(len(CASES)), -k):
            sim, state = prepared[i]
            sim.restore(state)
            s0, f0 = sim.stats.steps, sim.stats.rhs_evaluations
            wall, cpu = time.perf_counter(), time.thread_time()
            sim.advance(duration)
            cpus[k, i] = time.thread_time() - cpu
            walls[k, i] = time.perf_counter() - wall
            work[i] = (sim.stats.steps - s0, sim.stats.rhs_evaluations - f0)
    best_wall, best_cpu = walls.min(axis=0), cpus.min(axis=0)
    # Each round's ratio to the nominal run just before it: a host whose load drifts slows both alike.
    paired = np.median(cpus[:, :1] / cpus, axis=0)
    cases = []
    for i, (case, (sim, _)) in enumerate(zip(CASES, prepared, strict=True)):
        steps, fevals = work[i]
        cases.append({"case": case.name, "overrides": list(case.overrides), "rtf": duration / best_wall[i],
                      "ratio_to_nominal": best_wall[0] / best_wall[i], "cpu_rtf": duration / best_cpu[i],
                      "cpu_ratio_to_nominal": best_cpu[0] / best_cpu[i],
                      "paired_cpu_ratio_median": float(paired[i]), "steps_per_rev": steps / revs,
                      "rhs_per_rev": fevals / revs, "lateral_coordinates": sim.reduced.n_lateral,
                      "cpu_us_per_step": best_cpu[i] / steps * 1e6})
    both = cases[-1]
    return {"speed_rpm": SPEED_RPM, "timed_revs": revs, "rounds": rounds,
            "numba_threads": os.environ.get("NUMBA_NUM_THREADS", "unset"), "load_average": os.getloadavg()[0],
            "cases": cases, "faults_ratio": both["ratio_to_nominal"],
            "faults_cpu_ratio": both["cpu_ratio_to_nominal"],
            "faults_paired_cpu_ratio": both["paired_cpu_ratio_median"], "required_ratio": REQUIRED_RATIO}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench faults", description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    ap.add_argument("--quick", action="store_true", help="shorter runs, one round (smoke test)")
    args = ap.parse_args(argv)
    res = run(quick=args.quick)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f"fault cost at {res['speed_rpm']:g} rpm: {res['timed_revs']} timed revolutions, best of "
          f"{res['rounds']} rounds, NUMBA_NUM_THREADS={res['numba_threads']}, load average "
          f"{res['load_average']:.1f} on {os.cpu_count()} cores")
    print(f"{'case':34s} {'RTF':>6s} {'x nom.':>6s} {'CPU RTF':>7s} {'x nom.':>6s} {'paired':>6s} "
          f"{'coords':>6s} {'steps/rev':>9s} {'rhs/rev':>7s} {'CPU us/step':>11s}")
    for r in res["cases"]:
        print(f"{r['case']:34s} {r['rtf']:6.1f} {r['ratio_to_nominal']:6.2f} {r['cpu_rtf']:7.1f} "
              f"{r['cpu_ratio_to_nominal']:6.2f} {r['paired_cpu_ratio_median']:6.2f} "
              f"{r['lateral_coordinates']:6d} {r['steps_per_rev']:9.1f} {r['rhs_per_rev']:7.1f} "
              f"{r['cpu_us_per_step']:11.2f}")
    print("(x nom.: best-of-rounds ratio to the nominal case; paired: median over rounds of the CPU-time "
          "ratio to that round's nominal run)")
    for what, ratio in (("RTF", res["faults_ratio"]), ("CPU RTF", res["faults_cpu_ratio"]),
                        ("CPU time, paired median", res["faults_paired_cpu_ratio"])):
        verdict = "meets" if ratio >= res["required_ratio"] else "MISSES"
        print(f"crack + flexible stator: {ratio:.2f}x the nominal {what}; {verdict} the "
              f"{res['required_ratio']:g}x requirement (faults cost <= 20 %)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
