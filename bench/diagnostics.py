"""Diagnostics benchmark: the streaming `Monitor`'s share of one core at the rig's full data rate.

Data: the default 8 probes (4 X/Y planes) at 25.6 kHz from the simulator, after 0.3 s of transient, with
0.5 µm probe noise, fed as the rig would: 10-ms blocks (256 samples), each followed by its keyphasor pulses
and a speed reading. The figure is the core load, wall (and CPU) time of the monitor divided by the
duration of the data it analysed; the requirement is < 0.25 (keeping up with a quarter of a core). The
baseline, run in the same process on the same data, is the least any spectrum-based monitor does: one
1-s real FFT per channel per second of data; the ratio says what the monitor costs beyond it on this
machine, whatever its speed. Best of ``--repeats`` runs, each with a fresh monitor.

Run: ``python -m bench diagnostics`` (``--quick``: 0.5 s of data, one repeat).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from rotor_rig.config import load_config
from rotor_rig.diagnostics import Monitor, MonitorConfig
from rotor_rig.model import build_model
from rotor_rig.probes import ProbeBlock, default_probes, keyphasor_times
from rotor_rig.reduced_model import reduce_model
from rotor_rig.solver.simulator import Simulator
from rotor_rig.speed import RPM, SpeedProfile

TARGET_LOAD = 0.25
CASES = ((5200.0, "5200 rpm nominal"), (2000.0, "2000 rpm"))


def _data(speed_rpm: float, duration_s: float) -> tuple:
    cfg = load_config()
    sim = Simulator(reduce_model(build_model(cfg)), SpeedProfile.constant(speed_rpm))
    sim.advance(0.3)
    chunks = [sim.advance(0.01) for _ in range(int(round(duration_s / 0.01)))]
    probes = default_probes(cfg)
    blocks = [ProbeBlock.from_chunk(sim, c, probes, noise=0.5e-6, rng=1) for c in chunks]
    kps = [keyphasor_times(c) for c in chunks]
    speeds = [(float(c.t_s[0]), float(c.speed_rad_s[0] / RPM)) for c in chunks]
    return cfg, blocks, kps, speeds


def _monitor_once(cfg, blocks, kps, speeds) -> tuple[float, float, int]:
    m = Monitor(MonitorConfig.from_rig(cfg))
    c0, w0 = time.process_time(), time.perf_counter()
    n = 0
    for b, kp, sp in zip(blocks, kps, speeds, strict=True):
        m.feed_speed(*sp)
        n += len(m.feed_block(b))
        for t in kp:
            n += len(m.feed_keyphasor(float(t)))
    return time.perf_counter() - w0, time.process_time() - c0, n


def _baseline_once(blocks) -> float:
    data = np.concatenate([b.data for b in blocks], axis=1)
    n = min(int(blocks[0].fs_hz), data.shape[1])  # 1-s windows (the whole record if shorter)
    w0 = time.perf_counter()
    for i in range(0, data.shape[1] - n + 1, n):
        np.fft.rfft(data[:, i:i + n], axis=1)
    return time.perf_counter() - w0


def run(quick: bool = False, repeats: int = 3) -> dict:
    duration = 0.5 if quick else 2.0
    repeats = 1 if quick else repeats
    out = []
    for rpm, name in CASES:
        cfg, blocks, kps, speeds = _data(rpm, duration)
        data_s = sum(b.n_samples for b in blocks) / blocks[0].fs_hz
        runs = [_monitor_once(cfg, blocks, kps, speeds) for _ in range(repeats)]
        wall, cpu, revs = min(runs)
        base = min(_baseline_once(blocks) for _ in range(repeats))
        out.append({"case": name, "speed_rpm": rpm, "data_s": data_s, "channels": len(blocks[0].names),
                    "revolutions": revs, "wall_s": wall, "cpu_s": cpu, "load": wall / data_s,
                    "cpu_load": cpu / data_s, "baseline_s": base, "ratio_vs_baseline": wall / base,
                    "meets_target": wall / data_s < TARGET_LOAD})
    return {"target_load": TARGET_LOAD, "cases": out}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench diagnostics", description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    ap.add_argument("--quick", action="store_true", help="0.5 s of data, one run (smoke test)")
    ap.add_argument("--repeats", type=int, default=3, help="runs per case; the best counts")
    args = ap.parse_args(argv)
    res = run(quick=args.quick, repeats=args.repeats)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f"{'case':20s} {'data s':>6s} {'revs':>5s} {'wall s':>7s} {'load':>6s} {'CPU load':>8s} "
          f"{'x baseline':>10s}  (baseline: one 1-s rfft per channel per second)")
    for r in res["cases"]:
        print(f"{r['case']:20s} {r['data_s']:6.2f} {r['revolutions']:5d} {r['wall_s']:7.3f} {r['load']:6.3f} "
              f"{r['cpu_load']:8.3f} {r['ratio_vs_baseline']:9.0f}x  "
              f"{'meets' if r['meets_target'] else 'MISSES'} load < {res['target_load']:g}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
