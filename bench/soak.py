"""Soak benchmark: the rig as a user leaves it running, watched for memory growth, CPU and lost data.

``rotor-rig up --rtf 1`` (simulator, speed-command node, recorder and diagnostics node as separate
processes over Fast DDS, the default 8 probes at 25.6 kHz at 3000 rpm) runs for ``--minutes`` of wall time
on a private ROS domain. Every ``--sample-s`` seconds each process's resident memory (RSS) and CPU time are
read with psutil. At the end the simulator is paused (``rotor-rig cmd pause``), the rig stopped with Ctrl-C
(SIGINT) and the bag read back.

Figures, per node: RSS after the first minute and at the end (each the median of a minute of samples: a single
sample catches buffers at an arbitrary point of their cycle), growth between the two (the requirement is <= 5
%: the first minute holds the imports, the numba cache and the buffers filling up), the peak, and the mean CPU
load after the first minute. For the run: probe blocks in the bag against the chunks the simulator published
(its last SimStats), gaps between blocks, whether the bag is complete (its ``metadata.yaml`` counts equal the
messages read back), late chunks and the host's own stalls (the stall probe of ``bench rig``).

The baseline, run in this process before the rig starts, is the library alone at the same speed
(Simulator + probe blocks): its CPU seconds per simulated second; the rig's CPU per simulated second, all
nodes together, is printed as a ratio to it. ``python -m bench soak [--minutes N] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bench.rig_realtime import stall_probe_result, start_stall_probe
from bench.ros_domain import claimed_domain
from rotor_rig.bag.reader import committed_counts

SPEED_RPM = 3000.0  # `rotor-rig up`'s default start speed
FIRST_MINUTE_S = 60.0
WINDOW_S = 60.0  # RSS levels are medians over this long (see _node_figures)
MAX_GROWTH = 0.05
READY_TIMEOUT_S = 120.0
NODE_MODULES = {"nodes.simulator_node": "rig_simulator", "nodes.speed_command_node": "rig_speed_command",
                "nodes.recorder_node": "rig_recorder", "nodes.diagnostics_node": "rig_diagnostics"}


def library_cpu_per_sim_s(seconds: float = 5.0) -> float:
    """CPU seconds per simulated second of Simulator + ProbeSetup alone at SPEED_RPM, 10-ms chunks."""
    from rotor_rig.config import load_config
    from rotor_rig.model import build_model
    from rotor_rig.probes import ProbeSetup
    from rotor_rig.reduced_model import reduce_model
    from rotor_rig.solver.simulator import Simulator
    from rotor_rig.speed import SpeedProfile

    cfg = load_config()
    sim = Simulator(reduce_model(build_model(cfg)), SpeedProfile.constant(SPEED_RPM))
    setup = ProbeSetup.default(cfg)
    for _ in range(100):  # 1 s of transient, as the rig's start
        setup.block(sim, sim.advance(0.01))
    n = int(round(seconds / 0.01))
    c0 = time.process_time()
    for _ in range(n):
        setup.block(sim, sim.advance(0.01))
    return (time.process_time() - c0) / (n * 0.01)


def _processes(up_pid: int) -> dict[str, object]:
    """The supervisor and its node processes, by node name."""
    import psutil

    up = psutil.Process(up_pid)
    found: dict[str, object] = {"supervisor": up}
    for child in up.children(recursive=True):
        try:
            cmd = child.cmdline()
        except psutil.Error:
            continue
        for module, name in NODE_MODULES.items():
            if module in cmd:
                found[name] = child
    return found


def _sample(procs: dict[str, object]) -> dict[str, tuple[float, float]]:
    """Each process's (RSS in bytes, CPU seconds so far)."""
    import psutil

    out = {}
    for name, p in procs.items():
        try:
            with p.oneshot():
                t = p.cpu_times()
                out[name] = (float(p.memory_info().rss), t.user + t.system)
        except psutil.Error:
            pass
    return out


def _bag_check(bag_dir: Path) -> dict:
    """Blocks and gaps in the bag, the last SimStats, and whether metadata.yaml counts every message."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message
    from rotor_rig_msgs.msg import ProbeBlock, SimStats

    indices, counts, last_stats = [], {}, None
    for path in sorted(bag_dir.glob("*.mcap")):
        with path.open("rb") as f:
            for _, channel, message in make_reader(f).iter_messages():
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
                if channel.topic == "/rig/probes":
                    b = deserialize_message(message.data, ProbeBlock)
                    indices.append((int(b.first_sample_index), int(b.samples_per_channel)))
                elif channel.topic == "/rig/stats":
                    s = deserialize_message(message.data, SimStats)
                    if last_stats is None or s.chunks >= last_stats.chunks:
                        last_stats = s
    indices.sort()
    gaps = sum(1 for (a, n), (b, _) in zip(indices, indices[1:], strict=False) if a + n != b)
    meta = {topic: n for topic, n in committed_counts(bag_dir).items() if n}  # topics left empty: listed, 0
    return {"blocks_in_bag": len(indices), "gaps": gaps,
            "first_sample_index": indices[0][0] if indices else None,
            "chunks_published": int(last_stats.chunks) if last_stats is not None else None,
            "late_chunks": int(last_stats.late_chunks) if last_stats is not None else None,
            "sim_time_s": float(last_stats.sim_time_s) if last_stats is not None else None,
            "metadata_complete": meta == counts, "messages": counts}


def soak(minutes: float, sample_s: float, domain: int, work: Path) -> dict:
    run_dir = work / "run"
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
           "ROS_LOG_DIR": str(work / "ros_logs")}
    up = subprocess.Popen([sys.executable, "-m", "rotor_rig", "up", "--rtf", "1", "--record", str(run_dir),
                           "--domain-id", str(domain)], env=env, stdin=subprocess.DEVNULL,
                          stdout=subprocess.PIPE, stderr=(work / "up.stderr").open("wb"), text=True)
    try:
        deadline = time.monotonic() + READY_TIMEOUT_S
        for line in up.stdout:
            if line.startswith("rig up on"):
                break
            if time.monotonic() > deadline:
                raise RuntimeError("the rig did not come up")
        else:
            raise RuntimeError(f"rotor-rig up exited with {up.wait()}: "
                               + (work / "up.stderr").read_text(errors="replace")[-500:])
        procs = _processes(up.pid)
        missing = set(NODE_MODULES.values()) - set(procs)
        if missing:
            raise RuntimeError(f"node processes not found: {sorted(missing)}")
        wall = minutes * 60.0
        probe = start_stall_probe(wall)
        t0 = time.monotonic()
        samples: list[tuple[float, dict[str, tuple[float, float]]]] = [(0.0, _sample(procs))]
        while (now := time.monotonic() - t0) < wall:
            time.sleep(min(sample_s, max(0.0, wall - now)))
            if up.poll() is not None:
                raise RuntimeError(f"rotor-rig up exited with {up.returncode} after {now:.0f} s: "
                                   + (work / "up.stderr").read_text(errors="replace")[-500:])
            samples.append((time.monotonic() - t0, _sample(procs)))
        stalls = stall_probe_result(probe)
        # Pause first: stopping the simulator while its writers hold unacknowledged blocks would lose them.
        subprocess.run([sys.executable, "-m", "rotor_rig", "cmd", "pause", "--domain-id", str(domain)],
                       env=env, check=True, capture_output=True, timeout=60)
        time.sleep(3.0)  # two stats periods: the paused SimStats, with the final chunk count, is recorded
    finally:
        if up.poll() is None:
            up.send_signal(signal.SIGINT)
            try:
                up.wait(60)
            except subprocess.TimeoutExpired:
                up.kill()
                up.wait()
    rss_mib = {name: [[round(t, 1), round(v[name][0] / 2**20, 2)] for t, v in samples if name in v]
               for name in samples[-1][1]}  # each node's RSS over time, to tell a plateau from a leak
    return {"minutes": minutes, "up_exit_code": up.returncode, "nodes": _node_figures(samples),
            "rss_mib_over_time": rss_mib,
            **_bag_check(run_dir / "bag"), **stalls}


def _node_figures(samples: list[tuple[float, dict[str, tuple[float, float]]]]) -> dict[str, dict]:
    """Per node: RSS after the first minute and at the end, each the median over one minute of samples.

    A single sample would measure where in its cycle a buffer happens to be (the recorder's MCAP chunk
    fills to its size, is compressed and freed, about once a second): medians over a minute measure the
    level, and their ratio the growth.
    """
    t_ref = min(FIRST_MINUTE_S, samples[-1][0] / 2)
    window = min(WINDOW_S, samples[-1][0] / 4)
    first = [s for s in samples if t_ref <= s[0] <= t_ref + window] or [samples[0]]
    t_end = samples[-1][0]
    last = [s for s in samples if s[0] >= t_end - window] or [samples[-1]]
    ref = min(samples, key=lambda s: abs(s[0] - t_ref))
    end = samples[-1][1]
    out = {}
    for name in end:
        if name not in ref[1]:
            continue
        rss_ref = float(np.median([s[name][0] for _, s in first if name in s]))
        rss_end = float(np.median([s[name][0] for _, s in last if name in s]))
        cpu_ref, cpu_end = ref[1][name][1], end[name][1]
        out[name] = {"rss_first_minute_mib": rss_ref / 2**20, "rss_end_mib": rss_end / 2**20,
                     "growth": rss_end / rss_ref - 1.0,
                     "rss_peak_mib": max(s[name][0] for _, s in samples if name in s) / 2**20,
                     "cpu_load": (cpu_end - cpu_ref) / (t_end - ref[0]) if t_end > ref[0] else 0.0,
                     "cpu_s": cpu_end}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench soak", description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0, help="wall minutes of running (default 60)")
    ap.add_argument("--sample-s", type=float, default=5.0, help="seconds between samples (default 5)")
    ap.add_argument("--domain-id", type=int, default=None,
                    help="ROS_DOMAIN_ID of the rig (default: a free one of 1..101, claimed as the tests do)")
    ap.add_argument("--quick", action="store_true", help="2 minutes")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--keep", type=Path, default=None, metavar="DIR",
                    help="run in DIR (new or empty) and keep the recording there, to look at afterwards")
    args = ap.parse_args(argv)
    if args.quick:
        args.minutes = 2.0
    if not (args.minutes > 0 and args.sample_s > 0):
        print("bench soak: --minutes and --sample-s must be > 0", file=sys.stderr)
        return 2
    if args.keep is not None and args.keep.exists() and any(args.keep.iterdir()):
        print(f"bench soak: --keep {args.keep}: a new or empty directory", file=sys.stderr)
        return 2
    base = library_cpu_per_sim_s()
    with tempfile.TemporaryDirectory(prefix="soak_bench_") as tmp, claimed_domain(args.domain_id) as domain:
        where = Path(tmp) if args.keep is None else args.keep
        where.mkdir(parents=True, exist_ok=True)
        out = soak(args.minutes, args.sample_s, domain, where)
    rig_cpu = sum(n["cpu_load"] for k, n in out["nodes"].items() if k != "supervisor")
    out.update(speed_rpm=SPEED_RPM, library_cpu_per_sim_s=base, rig_cpu_per_sim_s=rig_cpu,
               ratio_vs_library=rig_cpu / base if base > 0 else None)
    lost = (out["chunks_published"] is None or out["blocks_in_bag"] != out["chunks_published"]
            or out["gaps"] != 0 or out["first_sample_index"] != 0)
    growth_ok = all(n["growth"] <= MAX_GROWTH for n in out["nodes"].values())
    out["ok"] = growth_ok and not lost and out["metadata_complete"]
    if args.json:
        print(json.dumps(out, indent=2))
        return 0 if out["ok"] else 1
    print(f"soak: rotor-rig up --rtf 1 at {SPEED_RPM:g} rpm for {args.minutes:g} min "
          f"(simulated {out['sim_time_s'] or 0:.1f} s)")
    print(f"{'process':<18} {'RSS 1 min':>10} {'RSS end':>9} {'growth':>7} {'peak':>8} {'CPU load':>9}")
    for name, n in out["nodes"].items():
        print(f"{name:<18} {n['rss_first_minute_mib']:8.1f}Mi {n['rss_end_mib']:7.1f}Mi "
              f"{100 * n['growth']:+6.1f}% {n['rss_peak_mib']:6.1f}Mi {100 * n['cpu_load']:8.1f}%")
    marks = [args.minutes * 60 * i / 6 for i in range(1, 7)]
    print("RSS (MiB) at " + ", ".join(f"{m / 60:.3g}" for m in marks) + " min:")
    for name, series in out["rss_mib_over_time"].items():
        at = [min(series, key=lambda p, m=m: abs(p[0] - m))[1] for m in marks]
        print(f"  {name:<18} " + " ".join(f"{v:7.1f}" for v in at))
    print(f"bag: {out['blocks_in_bag']} probe blocks of {out['chunks_published']} published, "
          f"{out['gaps']} gaps, "
          f"first sample {out['first_sample_index']}, metadata.yaml complete: "
          f"{'yes' if out['metadata_complete'] else 'NO'}; late chunks {out['late_chunks']}; host stalls "
          f"> 8 ms: {out['host_stalls']} (worst {out['host_worst_stall_ms']:.0f} ms)")
    print(f"CPU per simulated second: rig (all nodes) {rig_cpu:.3f} s, library alone {base:.3f} s "
          f"(this process): ratio {out['ratio_vs_library']:.2f}")
    print(f"growth after the first minute <= {100 * MAX_GROWTH:g} % per node: "
          f"{'yes' if growth_ok else 'NO'}; "
          f"no block lost: {'yes' if not lost else 'NO'}")
    return 0 if out["ok"] else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
