"""Sweep benchmark: wall time of the paper's full speed sweep, on all cores and on one.

The sweep is the paper's (MODEL.md §12.1): 1000–8000 rpm in steps of 20 rpm (351 values), each value
150 transient and 64 recorded revolutions (a non-periodic value is recorded for 256 revolutions in all,
and gets a Lyapunov exponent where that vote decides its class), at the sweep's default integrator
tolerance. Four runs of the same `run_sweep` call, each timed from the call to its return (process
start-up, model reduction in every process, classification and result transfer included; writing files
and figures not):

* (a) continuation in both directions on all cores: 702 runs, one chain per direction;
* (b) fixed initial conditions (each value from the static equilibrium) on all cores: 351 runs;
* (c) the single-core figure: (b) again with ``workers=1``, in this process, on every value (no subset,
  no scaling);
* (e) continuation in both directions again, the two chains one after the other in one process: the
  baseline of the performance issue, which asks for (a) <= 0.5 (e); the two must give identical runs.

The ratio is (c)/(b), the same work on one core and on all. Then (d), an eccentricity sweep (0.1–0.8 mm,
8 values, fixed starts, short runs) in this process, timed twice: the old path, rebuilding and re-reducing
the model for every value, and the current one, one reduced model for all values with the eccentricity set
as a force parameter; both must give bit-identical results, and the ratio is old / new.

Each run's "work" is the sum of its values' own wall times (in whichever process ran them); work / (wall
× processes) is the parallel efficiency.
"CPU s" is the CPU time of this process and its worker processes over the run, and "load" the 1-minute
load average just before it: on a shared machine, wall time above CPU time / processes is time spent
waiting for a core. (b) and (c) must give bit-identical results, which the benchmark checks.

Run: ``python -m bench sweep`` (``--quick``: every 25th value, 15 in all, for a smoke test).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time

from rotor_rig.config import load_config
from rotor_rig.model import build_model
from rotor_rig.reduced_model import reduce_model
from rotor_rig.sweep_runner import run_sweep
from rotor_rig.sweeps import SweepResult, SweepSpec, config_for, run_value

TARGET_S = 60.0  # the requirement for the full sweep on this 2-core machine
AIM_S = 15.0
REQUIRED_CONTINUATION_RATIO = 0.5  # issue 14: (a) at most half the sequential directions' wall time (e)


def _spec(quick: bool, initial: str) -> SweepSpec:
    # --quick keeps the per-value work (shorter transients leave values unsettled, which then take the
    # 4x longer non-periodic path) and takes every 25th value.
    step = 500.0 if quick else 20.0
    return SweepSpec.from_range("speed", 1000.0, 8000.0, step, transient_revs=150, recorded_revs=64,
                                initial=initial)


def _cpu_s() -> float:
    """CPU seconds of this process and its reaped children (the pool's processes, once shut down)."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def _timed(name: str, cfg, spec: SweepSpec, workers: int) -> tuple[dict, SweepResult]:
    load = os.getloadavg()[0]
    cpu0 = _cpu_s()
    t0 = time.perf_counter()
    res = run_sweep(cfg, spec, workers=workers)
    wall = time.perf_counter() - t0
    cpu = _cpu_s() - cpu0
    work = float(sum(p.wall_s for p in res.points))
    n_proc = 1 if workers == 1 else min(workers, len(spec.directions) if spec.initial == "continuation"
                                        else len(spec.values))
    return {
        "case": name,
        "initial": spec.initial,
        "runs": len(res.points),
        "processes": n_proc,
        "wall_s": wall,
        "per_run_ms": 1e3 * wall / len(res.points),
        "work_s": work,
        "efficiency": work / (wall * n_proc),
        "cpu_s": cpu,
        "load_before": load,
        "classes": res.summary()["classes"],
    }, res


def eccentricity_rebuild_vs_shared(cfg) -> dict:
    """(d): one eccentricity sweep, each value on its own rebuilt model (before) and on one shared one."""
    spec = SweepSpec.from_range("eccentricity", 1e-4, 8e-4, 1e-4, transient_revs=20, recorded_revs=32,
                                chaos_revs=32, initial="fixed", lyapunov="never")
    shared = reduce_model(build_model(cfg))
    run_value(cfg, spec, spec.values[0], "fixed", reduced=shared)  # numba and caches warm for both
    t0 = time.perf_counter()
    before = [run_value(cfg, spec, v, "fixed",
                        reduced=reduce_model(build_model(config_for(cfg, spec.kind, v))))[0]
              for v in spec.values]
    t1 = time.perf_counter()
    shared = reduce_model(build_model(cfg))  # charged to the new path: its one model per process
    after = [run_value(cfg, spec, v, "fixed", reduced=shared)[0] for v in spec.values]
    t2 = time.perf_counter()
    same = SweepResult(spec, {}, before, 0.0, "").same_runs(SweepResult(spec, {}, after, 0.0, ""))
    return {"values": len(spec.values), "rebuild_per_value_s": t1 - t0, "shared_model_s": t2 - t1,
            "ratio": (t1 - t0) / (t2 - t1), "identical": same}


def run(quick: bool = False, workers: int | None = None) -> dict:
    """Time (a), (b) and (c) (see the module docstring); ``workers`` defaults to all cores."""
    cfg = load_config()
    n = workers or os.cpu_count() or 1
    cont, fixed = _spec(quick, "continuation"), _spec(quick, "fixed")
    # Warm the numba cache and this process's model once, so (c), which runs here, is not charged for it
    # while (a) and (b) pay for their fresh processes.
    run_sweep(cfg, SweepSpec.from_range("speed", 5200.0, 5200.0, 1.0, transient_revs=1, recorded_revs=32),
              workers=1)
    a, res_a = _timed(f"(a) continuation up + down, {n} cores", cfg, cont, n)
    b, res_b = _timed(f"(b) fixed initial conditions, {n} cores", cfg, fixed, n)
    c, res_c = _timed("(c) fixed initial conditions, 1 core", cfg, fixed, 1)
    e, res_e = _timed("(e) continuation up, then down, 1 core", cfg, cont, 1)
    s = fixed
    return {
        "sweep": {"kind": s.kind, "start_rpm": s.values[0], "stop_rpm": s.values[-1], "values": len(s.values),
                  "transient_revs": s.transient_revs, "recorded_revs": s.recorded_revs,
                  "chaos_revs": s.chaos_revs, "rtol": s.rtol, "lyapunov": s.lyapunov},
        "cpu_count": os.cpu_count(),
        "numba_threads": os.environ.get("NUMBA_NUM_THREADS", "unset"),
        "cases": [a, b, c, e],
        "speedup_fixed": c["wall_s"] / b["wall_s"],
        "parallel_equals_single_core": res_b.same_runs(res_c),
        # Issue 14 item 2: both directions against the two chains one after the other (the baseline).
        "continuation_ratio_to_sequential": a["wall_s"] / e["wall_s"],
        "continuation_parallel_equals_sequential": res_a.same_runs(res_e),
        "required_continuation_ratio": REQUIRED_CONTINUATION_RATIO,
        "target_s": TARGET_S,
        "aim_s": AIM_S,
        "eccentricity_sweep": eccentricity_rebuild_vs_shared(cfg),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench sweep", description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    ap.add_argument("--quick", action="store_true", help="a short sweep (smoke test)")
    ap.add_argument("--workers", type=int, default=None,
                    help="processes for (a) and (b) (default: all cores)")
    args = ap.parse_args(argv)
    res = run(quick=args.quick, workers=args.workers)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    s = res["sweep"]
    print(f"speed sweep {s['start_rpm']:g}-{s['stop_rpm']:g} rpm, {s['values']} values, "
          f"{s['transient_revs']} transient + {s['recorded_revs']} recorded rev "
          f"(non-periodic: {s['chaos_revs']}), rtol {s['rtol']:g}, Lyapunov {s['lyapunov']}; "
          f"{res['cpu_count']} cores, NUMBA_NUM_THREADS={res['numba_threads']}")
    print(f"{'case':42s} {'runs':>5s} {'procs':>5s} {'wall s':>8s} {'ms/run':>7s} {'work s':>7s} "
          f"{'effic.':>6s} {'CPU s':>7s} {'load':>5s}")
    for r in res["cases"]:
        print(f"{r['case']:42s} {r['runs']:5d} {r['processes']:5d} {r['wall_s']:8.2f} {r['per_run_ms']:7.1f} "
              f"{r['work_s']:7.2f} {r['efficiency']:6.2f} {r['cpu_s']:7.2f} {r['load_before']:5.2f}")
    a, b, c, e = res["cases"]
    print(f"speed-up of {b['processes']} processes over 1 (fixed, same {s['values']} values): "
          f"{res['speedup_fixed']:.2f}x ({b['wall_s']:.1f} s vs {c['wall_s']:.1f} s); results identical: "
          f"{'yes' if res['parallel_equals_single_core'] else 'NO'}")
    if args.quick:
        print("(--quick: a shortened sweep; the 60-s requirement and 15-s aim apply to the full one)")
    for r in () if args.quick else (a, b):
        verdict = "meets" if r["wall_s"] <= res["target_s"] else "MISSES"
        aim = "within" if r["wall_s"] <= res["aim_s"] else "above"
        print(f"{r['case']}: {verdict} the {res['target_s']:g}-s requirement, "
              f"{aim} the {res['aim_s']:g}-s aim")
    ratio = res["continuation_ratio_to_sequential"]
    verdict = "meets" if ratio <= res["required_continuation_ratio"] else "MISSES"
    print(f"continuation, both directions: {ratio:.3f}x the sequential directions ({a['wall_s']:.1f} s vs "
          f"{e['wall_s']:.1f} s); results identical: "
          f"{'yes' if res['continuation_parallel_equals_sequential'] else 'NO'}; {verdict} the "
          f"<= {res['required_continuation_ratio']:g}x requirement")
    print("classes (fixed): " + ", ".join(f"{k} {v}" for k, v in b["classes"].items()))
    d = res["eccentricity_sweep"]
    print(f"(d) eccentricity sweep, {d['values']} values, 1 process: rebuilding the model per value "
          f"{d['rebuild_per_value_s']:.2f} s (before), one reduced model {d['shared_model_s']:.2f} s (now): "
          f"{d['ratio']:.2f}x; results identical: {'yes' if d['identical'] else 'NO'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
