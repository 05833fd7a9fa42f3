"""Dataset benchmark: simulated seconds per wall second of `rotor-rig dataset`, against the library alone.

Runs 0..N−1 of a dataset (seed 3, the default faults mix, 6-s runs; ``--quick``: 3 runs of 2 s) are written
in this process, one after the other, as one local worker writes them (`nodes.dataset_writer.write_run`:
the scenario writer's rig bag and scenario.json). The baseline is the bare `Simulator` on the same run: its
model, its speed profile and its fault schedule, advanced over the run in one call, no probes, messages or
bag. Each run's baseline is timed right before it, so a host whose speed drifts slows both alike; the
figure is the ratio of the totals. The issue asks for at least 0.7.

Run: ``NUMBA_NUM_THREADS=1 python -m bench dataset [--quick] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

from nodes.dataset_writer import write_run
from rotor_rig.dataset import DatasetSpec, FaultsMix, draw_run, draw_scenario
from rotor_rig.model import build_model
from rotor_rig.reduced_model import reduce_model
from rotor_rig.solver.simulator import Simulator

SEED = 3
REQUIRED_RATIO = 0.7


def library_seconds(spec: DatasetSpec, index: int) -> float:
    """Wall time of the bare Simulator over run ``index`` (model reduction not included)."""
    sc = draw_scenario(spec, index)
    cfg = sc.config()
    schedule = sc.fault_schedule()
    sim = Simulator(reduce_model(build_model(cfg)), sc.speed_profile(),
                    params=schedule.parameters_at(cfg, 0.0))
    schedule.apply(sim, cfg)
    t0 = time.perf_counter()
    sim.advance(spec.duration_s)
    return time.perf_counter() - t0


def run(quick: bool = False) -> dict:
    n, duration = (3, 2.0) if quick else (6, 6.0)
    spec = DatasetSpec(n, SEED, FaultsMix.default(), duration)
    runs = []
    with tempfile.TemporaryDirectory(prefix="bench_dataset_") as warm:
        write_run(warm, spec.to_dict(), n - 1)  # compiles and loads everything once, untimed
        for i in range(n):
            lib = library_seconds(spec, i)
            with tempfile.TemporaryDirectory(prefix="bench_dataset_") as out:
                t0 = time.perf_counter()
                write_run(out, spec.to_dict(), i)
                wall = time.perf_counter() - t0
            runs.append({"index": i, "fault_kind": draw_run(spec, i)[0], "library_s": lib,
                         "dataset_s": wall, "ratio": lib / wall})
    lib_total = sum(r["library_s"] for r in runs)
    ds_total = sum(r["dataset_s"] for r in runs)
    simulated = n * duration
    return {"seed": SEED, "runs": runs, "duration_s": duration,
            "numba_threads": os.environ.get("NUMBA_NUM_THREADS", "unset"),
            "library_rtf": simulated / lib_total, "dataset_rtf": simulated / ds_total,
            "ratio": lib_total / ds_total, "required_ratio": REQUIRED_RATIO}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench dataset", description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    ap.add_argument("--quick", action="store_true", help="3 runs of 2 s (smoke test)")
    args = ap.parse_args(argv)
    res = run(quick=args.quick)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f"dataset seed {res['seed']}, {len(res['runs'])} runs of {res['duration_s']:g} s, one process, "
          f"NUMBA_NUM_THREADS={res['numba_threads']}")
    print(f"{'run':>4} {'fault kind':18s} {'library s':>9} {'dataset s':>9} {'ratio':>6}")
    for r in res["runs"]:
        print(f"{r['index']:4d} {r['fault_kind']:18s} {r['library_s']:9.3f} {r['dataset_s']:9.3f} "
              f"{r['ratio']:6.3f}")
    verdict = "meets" if res["ratio"] >= res["required_ratio"] else "MISSES"
    print(f"dataset RTF {res['dataset_rtf']:.2f} against the library's {res['library_rtf']:.2f}: "
          f"{res['ratio']:.3f}x; {verdict} the {res['required_ratio']:g}x requirement")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
