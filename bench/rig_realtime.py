"""Rig benchmark: does the simulator node hold real time, and how fast can the whole rig run?

The rig runs as in use: simulator, speed-command node and recorder as separate processes over Fast DDS,
all eight probes at 25.6 kHz (100 blocks of 8 × 256 samples per simulated second), at 3750 rpm, the
slowest case of the solver benchmark (heavy rub near the first critical).

1. Real time: RTF 1.0 for ``--duration`` s (60 by default) after a 3-s warm-up; a chunk is late when the
   simulator publishes it more than half a chunk period after the wall-clock instant its last sample stands
   for (SimStats.late_chunks).
2. Fast-forward: a ladder of target factors, ``--ff-seconds`` each; a factor is sustainable when the
   achieved RTF is within 2 % of it, the recorder's bag holds every probe block without a gap and at most
   5 % of the chunks are late (the host's stalls, below, make some late at any pace). Then as fast as
   possible (RTF 0), for the raw figure.

Beside each window a stall probe runs in a process of its own: a loop sleeping 2 ms that counts the wake-ups
later than 8 ms. It measures the host, not the rig: on a virtual machine whose vCPUs are descheduled now and
then, every process stalls together, and a late chunk during such a stall is the host's.

The baseline, run in this process, is the library alone at the same speed (Simulator.advance plus the
probe block, no ROS): each rig figure is also printed as a ratio to it. Per-core figures: run with
``NUMBA_NUM_THREADS=1``. ``python -m bench rig [--quick] [--json]``.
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

from bench.ros_domain import claimed_domain
from rotor_rig.bag.reader import committed_counts

SPEED_RPM = 3750.0
WARMUP_S = 3.0
LADDER = (2.0, 4.0, 6.0, 8.0, 12.0)
IDLE_WINDOW_S = 5.0  # the paused simulator's CPU is measured over this long
IDLE_CPU_MAX = 0.02  # issue 14: a paused or stopped-at-end simulator uses < 2 % of a core
LATE_FRACTION = 0.05  # a sustained pace loses its timing in host stalls only, not by falling behind


STALL_PROBE = """
import sys, time
end = time.monotonic() + float(sys.argv[1]); t = time.monotonic(); n = 0; worst = 0.0
while t < end:
    time.sleep(0.002); now = time.monotonic(); gap = now - t; t = now
    if gap > 0.008:
        n += 1; worst = max(worst, gap)
print(n, worst)
"""


def start_stall_probe(seconds: float) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", STALL_PROBE, str(seconds)], stdout=subprocess.PIPE,
                            text=True)


def stall_probe_result(proc: subprocess.Popen) -> dict:
    out, _ = proc.communicate(timeout=60)
    n, worst = out.split()
    return {"host_stalls": int(n), "host_worst_stall_ms": 1e3 * float(worst)}


def library_rtf(seconds: float = 5.0) -> float:
    """Simulated seconds per wall second of Simulator + ProbeSetup alone, 10-ms chunks."""
    from rotor_rig.config import load_config
    from rotor_rig.model import build_model
    from rotor_rig.probes import ProbeSetup
    from rotor_rig.reduced_model import reduce_model
    from rotor_rig.solver.simulator import Simulator
    from rotor_rig.speed import SpeedProfile

    cfg = load_config()
    sim = Simulator(reduce_model(build_model(cfg)), SpeedProfile.constant(SPEED_RPM))
    setup = ProbeSetup.default(cfg)
    for _ in range(100):  # 1 s of transient, as the rig's warm-up
        setup.block(sim, sim.advance(0.01))
    n = int(round(seconds / 0.01))
    t0 = time.perf_counter()
    for _ in range(n):
        setup.block(sim, sim.advance(0.01))
    return n * 0.01 / (time.perf_counter() - t0)


class Rig:
    """The three nodes on a private domain, and a node of our own reading /rig/stats."""

    def __init__(self, rtf: float, bag_dir: Path, log_dir: Path, domain: int) -> None:
        env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
               "ROS_LOG_DIR": str(log_dir)}
        for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_LOG_DIR"):
            os.environ[k] = env[k]  # for this process's own node

        def start(module: str, *params: str) -> subprocess.Popen:
            args = [sys.executable, "-m", module, "--ros-args"]
            for p in params:
                args += ["-p", p]
            log = (log_dir / f"{module.split('.')[-1]}.log").open("w")
            return subprocess.Popen(args, env=env, stdout=log, stderr=subprocess.STDOUT)

        self.bag_dir = bag_dir
        self.procs = [start("nodes.recorder_node", f"bag_dir:={bag_dir}", "use_sim_time:=true"),
                      start("nodes.simulator_node", f"real_time_factor:={rtf}", "stats_period_s:=0.5",
                            "start_paused:=true", "await_subscribers:=['rig_recorder']"),
                      start("nodes.speed_command_node", f"start_rpm:={SPEED_RPM}")]
        import rclpy
        from rotor_rig_msgs.msg import SimStats
        from std_srvs.srv import Trigger

        from nodes import topics

        rclpy.init()
        self.rclpy = rclpy
        self.node = rclpy.create_node("rig_bench")
        self.stats: list[tuple[float, object]] = []
        self.node.create_subscription(SimStats, topics.STATS.name,
                                      lambda m: self.stats.append((time.monotonic(), m)), 100)
        recorded = topics.RECORDED

        def recorder_ready() -> bool:
            subs = {t.name: self.node.get_subscriptions_info_by_topic(t.name) for t in recorded}
            return all(any(i.node_name == "rig_recorder" for i in s) for s in subs.values())

        self.spin_until(recorder_ready, 60.0, "the recorder")
        client = self.node.create_client(Trigger, "/rig/resume")
        self.spin_until(lambda: client.wait_for_service(timeout_sec=0.1), 60.0, "/rig/resume")
        future = client.call_async(Trigger.Request())
        self.spin_until(future.done, 30.0, "the resume answer")
        self.spin_until(lambda: self.stats and not self.stats[-1][1].paused, 60.0, "the run to start")

    def spin_until(self, cond, timeout_s: float, what: str, watch: bool = True) -> None:
        deadline = time.monotonic() + timeout_s
        while not cond():
            for p in self.procs if watch else ():
                if p.poll() is not None:
                    raise RuntimeError(f"{p.args[2]} exited with {p.returncode} while waiting for {what}")
            if time.monotonic() > deadline:
                raise RuntimeError(f"timed out waiting for {what}")
            self.rclpy.spin_once(self.node, timeout_sec=0.05)

    def spin_for(self, seconds: float, watch: bool = True) -> None:
        end = time.monotonic() + seconds
        self.spin_until(lambda: time.monotonic() >= end, seconds + 5.0, "the end of the window", watch)

    def window(self, seconds: float) -> dict:
        """Achieved RTF and late chunks over the next ``seconds`` of wall time."""
        self.spin_until(lambda: bool(self.stats), 30.0, "stats")
        w0, s0 = self.stats[-1]
        self.spin_for(seconds)
        w1, s1 = self.stats[-1]
        return {"wall_s": w1 - w0, "sim_s": s1.sim_time_s - s0.sim_time_s,
                "rtf": (s1.sim_time_s - s0.sim_time_s) / (w1 - w0), "chunks": s1.chunks - s0.chunks,
                "late_chunks": s1.late_chunks - s0.late_chunks}

    def close(self) -> dict:
        """Pause the simulator, let the recorder drain, stop everything and check the bag: blocks, gaps.

        Stopping the simulator while its writers still hold unacknowledged blocks would lose them; pausing
        first leaves them to be delivered."""
        from std_srvs.srv import Trigger

        client = self.node.create_client(Trigger, "/rig/pause")
        future = client.call_async(Trigger.Request())
        self.spin_until(future.done, 30.0, "the pause answer")
        n = len(self.stats)
        self.spin_until(lambda: len(self.stats) > n + 1 and self.stats[-1][1].paused, 30.0, "paused stats")
        final = self.stats[-1][1].chunks
        deadline = time.monotonic() + 60.0
        while committed_counts(self.bag_dir).get("/rig/probes", 0) < final and time.monotonic() < deadline:
            self.spin_for(0.5)
        idle = self.idle_cpu(IDLE_WINDOW_S)
        for p in self.procs[1:]:
            _stop(p)
        _stop(self.procs[0])
        self.node.destroy_node()
        self.rclpy.try_shutdown()
        indices = _bag_indices(self.bag_dir)
        gaps = sum(1 for a, b in zip(indices, indices[1:], strict=False) if b - a != 256)
        return {"blocks_in_bag": len(indices), "gaps": gaps, "chunks_published": final, **idle}

    def idle_cpu(self, seconds: float) -> dict:
        """CPU time per wall second of the paused simulator and of the speed node over ``seconds``: a
        simulator paused, or stopped at its stop_at_s (the same state), should cost next to nothing."""
        import psutil

        procs = {"paused_simulator_cpu": psutil.Process(self.procs[1].pid),
                 "idle_speed_node_cpu": psutil.Process(self.procs[2].pid)}
        t0 = {k: sum(p.cpu_times()[:2]) for k, p in procs.items()}
        w0 = time.monotonic()
        self.spin_for(seconds)
        wall = time.monotonic() - w0
        return {k: (sum(p.cpu_times()[:2]) - t0[k]) / wall for k, p in procs.items()}


def _stop(p: subprocess.Popen) -> None:
    if p.poll() is None:
        p.send_signal(signal.SIGINT)
        try:
            p.wait(20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def _bag_indices(bag_dir: Path) -> list[int]:
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message
    from rotor_rig_msgs.msg import ProbeBlock

    out = []
    for path in sorted(bag_dir.glob("*.mcap")):
        with path.open("rb") as f:
            for _, channel, message in make_reader(f).iter_messages(topics=["/rig/probes"]):
                del channel
                out.append(deserialize_message(message.data, ProbeBlock).first_sample_index)
    return sorted(out)


def run_case(rtf: float, seconds: float, domain: int, work: Path) -> dict:
    case = work / f"rtf_{rtf:g}"
    case.mkdir()
    rig = Rig(rtf, case / "bag", case, domain)
    try:
        rig.spin_for(WARMUP_S)
        probe = start_stall_probe(seconds)
        result = rig.window(seconds)
        stalls = stall_probe_result(probe)
    finally:
        bag = rig.close()
    return {"target_rtf": rtf, **result, **bag, **stalls}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench rig", description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0, help="real-time window (s), default 60")
    ap.add_argument("--ff-seconds", type=float, default=10.0, help="wall seconds per fast-forward factor")
    ap.add_argument("--domain-id", type=int, default=None,
                    help="ROS_DOMAIN_ID of the rig (default: a free one of 1..101, claimed as the tests do)")
    ap.add_argument("--quick", action="store_true", help="10-s real-time window, 4-s fast-forward steps")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.duration, args.ff_seconds = 10.0, 4.0
    base = library_rtf()
    out: dict = {"speed_rpm": SPEED_RPM, "library_rtf": base, "cases": []}
    with tempfile.TemporaryDirectory(prefix="rig_bench_") as tmp, claimed_domain(args.domain_id) as domain:
        work = Path(tmp)
        rt = run_case(1.0, args.duration, domain, work)
        out["cases"].append(rt)
        sustainable = 1.0 if rt["gaps"] == 0 else 0.0
        for rtf in LADDER:
            r = run_case(rtf, args.ff_seconds, domain, work)
            out["cases"].append(r)
            ok = abs(r["rtf"] / rtf - 1) <= 0.02 and r["gaps"] == 0 \
                and r["blocks_in_bag"] == r["chunks_published"] \
                and r["late_chunks"] <= LATE_FRACTION * r["chunks"]
            if not ok:
                break
            sustainable = rtf
        asap = run_case(0.0, args.ff_seconds, domain, work)
        out["cases"].append(asap)
    out["sustainable_rtf"] = sustainable
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"library alone at {SPEED_RPM:g} rpm (Simulator + probe blocks, this process): RTF {base:.1f}")
    print(f"{'target':>7} {'wall s':>7} {'RTF':>7} {'/lib':>6} {'chunks':>7} {'late':>5} {'bag blocks':>10} "
          f"{'gaps':>5} {'host stalls (worst ms)':>23}")
    for c in out["cases"]:
        print(f"{c['target_rtf']:7g} {c['wall_s']:7.1f} {c['rtf']:7.2f} {c['rtf'] / base:6.3f} "
              f"{c['chunks']:7d} {c['late_chunks']:5d} {c['blocks_in_bag']:10d} {c['gaps']:5d} "
              f"{c['host_stalls']:13d} ({c['host_worst_stall_ms']:5.0f})")
    print(f"real time held over {rt['wall_s']:.0f} s: {'yes' if rt['late_chunks'] == 0 else 'NO'} "
          f"({rt['late_chunks']} late of {rt['chunks']} chunks; an idle probe process saw "
          f"{rt['host_stalls']} host stalls > 8 ms, the worst {rt['host_worst_stall_ms']:.0f} ms)")
    idle = max(c["paused_simulator_cpu"] for c in out["cases"])
    print(f"paused simulator (after each window, {IDLE_WINDOW_S:g} s): at most {100 * idle:.1f} % of a core "
          f"({'meets' if idle < IDLE_CPU_MAX else 'MISSES'} < {100 * IDLE_CPU_MAX:g} %); the idle speed node "
          f"{100 * max(c['idle_speed_node_cpu'] for c in out['cases']):.1f} %")
    print(f"highest sustainable fast-forward factor (ladder {', '.join(f'{x:g}' for x in LADDER)}): "
          f"{sustainable:g}; as fast as possible: RTF {asap['rtf']:.2f} "
          f"({asap['rtf'] / base:.3f} of the library)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
