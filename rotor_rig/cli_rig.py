"""``rotor-rig up | cmd | run``: the ROS 2 rig from the shell (the nodes of ``nodes/`` as processes).

``up`` runs the rig (simulator, speed-command node and, unless ``--no-record``, the recorder) until Ctrl-C or
a node dies; ``cmd`` sends one speed command or simulator service call to a running rig and prints its answer;
``run`` is the main job: a whole speed profile, fast-forwarded, recorded, read back and summarised.

rclpy and ``nodes`` are imported inside the command functions only: ``rotor_rig`` stays the ROS-free library.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import random
import signal
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .config import RigConfig
from .errors import ConfigError, RotorRigError

# The main job: a run-up 1000 -> 8000 rpm at 500 rpm/s with a 10-s dwell at the reference point 5200 rpm.
DEFAULT_RUN_PROFILE = "hold:1000:2,ramp:5200:500,hold:5200:10,ramp:8000:500,hold:8000:2"
DEFAULT_RUN_RTF = 5.0
DEFAULT_UP_RTF = 1.0
DEFAULT_START_RPM = 3000.0
DEFAULT_CMD_TIMEOUT_S = 5.0
CHUNK_S = 0.01  # the simulator's chunk (its default), passed explicitly so the run can count blocks
STATS_PERIOD_S = 0.25
READY_TIMEOUT_S = 60.0  # process start (numba cache, rclpy) and discovery on a loaded 2-core machine
DRAIN_TIMEOUT_S = 15.0
STALL_TIMEOUT_S = 30.0  # wall seconds without simulation progress before a run gives up
MAX_RTF = 1000.0

SIMULATOR, SPEED, RECORDER = "rig_simulator", "rig_speed_command", "rig_recorder"
DIAGNOSTICS, VIEWER = "rig_diagnostics", "rig_viewer"
MODULES = {SIMULATOR: "nodes.simulator_node", SPEED: "nodes.speed_command_node",
           RECORDER: "nodes.recorder_node", DIAGNOSTICS: "nodes.diagnostics_node",
           VIEWER: "nodes.viewer_node"}
DEFAULT_VIEW_PORT = 9090
EXIT_OK, EXIT_ERROR, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class _TerminatedError(Exception):
    """SIGTERM, turned into the same clean stop as Ctrl-C."""


# ----------------------------------------------------------------------------------------------------------
# Parser


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Register ``up``, ``cmd`` and ``run``."""
    ros = argparse.ArgumentParser(add_help=False)
    ros.add_argument("--domain-id", type=int, default=None, metavar="N",
                     help="ROS_DOMAIN_ID of the rig (default: the environment's)")

    p = sub.add_parser("run", parents=[common, ros],
                       help="main job: a speed profile on the ROS rig, recorded, read back, summarised")
    p.add_argument("--profile", default="default", metavar="default|FILE|TEXT",
                   help="'default' (run-up 1000 -> 8000 rpm with a dwell at 5200 rpm), a file of segments, "
                        "or segment text such as hold:2500:20,ramp:6000:1000,hold:6000:5")
    p.add_argument("--rtf", type=float, default=DEFAULT_RUN_RTF, metavar="X",
                   help=f"real-time factor, 0 = as fast as possible (default {DEFAULT_RUN_RTF:g})")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="run directory (default recordings/<UTC timestamp>/); the bag goes into DIR/bag")
    p.add_argument("--live-diagnostics", action="store_true",
                   help="also run the diagnostics node live (its events go into the bag); the summary's "
                        "diagnosis is always computed from the recording")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("up", parents=[common, ros], help="run the ROS rig until Ctrl-C or a node dies")
    p.add_argument("--rtf", type=float, default=DEFAULT_UP_RTF, metavar="X",
                   help=f"real-time factor, 0 = as fast as possible (default {DEFAULT_UP_RTF:g})")
    p.add_argument("--start-rpm", type=float, default=DEFAULT_START_RPM, metavar="R",
                   help=f"initial speed when no --profile is given (rpm, default {DEFAULT_START_RPM:g})")
    p.add_argument("--profile", default=None, metavar="FILE|TEXT", help="initial speed profile")
    rec = p.add_mutually_exclusive_group()
    rec.add_argument("--record", type=Path, default=None, metavar="DIR",
                     help="run directory (default recordings/<UTC timestamp>/); the bag goes into DIR/bag")
    rec.add_argument("--no-record", action="store_true", help="start no recorder")
    p.add_argument("--view", action="store_true",
                   help="also start the viewer node: the live rig in Rerun's web viewer on 127.0.0.1 "
                        "(the URL is printed)")
    p.add_argument("--view-rrd", type=Path, default=None, metavar="FILE",
                   help="also start the viewer node, recording the live Rerun stream into FILE (.rrd)")
    p.add_argument("--view-port", type=int, default=DEFAULT_VIEW_PORT, metavar="N",
                   help=f"web viewer port with --view (default {DEFAULT_VIEW_PORT}; 0 picks a free one)")
    p.set_defaults(func=cmd_up)

    p = sub.add_parser("cmd", help="send a speed command or a simulator request to a running rig")
    cmds = p.add_subparsers(dest="rig_command", required=True, metavar="COMMAND")
    leaf = argparse.ArgumentParser(add_help=False, parents=[ros])
    leaf.add_argument("--timeout", type=float, default=DEFAULT_CMD_TIMEOUT_S, metavar="S",
                      help=f"seconds to wait for the rig's answer (default {DEFAULT_CMD_TIMEOUT_S:g})")
    rate = {"type": float, "default": 0.0, "metavar": "R",
            "help": "ramp rate (rpm/s; default: the speed node's, 500)"}

    def add(name: str, help_: str) -> argparse.ArgumentParser:
        return cmds.add_parser(name, parents=[common, leaf], help=help_)

    c = add("goto", "ramp to a speed, then hold")
    c.add_argument("--to", type=float, required=True, metavar="RPM", dest="to_rpm")
    c.add_argument("--rate", **rate)
    for name, word in (("runup", "up"), ("coastdown", "down")):
        c = add(name, f"ramp {word} from one speed to another")
        c.add_argument("--from", type=float, required=True, metavar="RPM", dest="from_rpm")
        c.add_argument("--to", type=float, required=True, metavar="RPM", dest="to_rpm")
        c.add_argument("--rate", **rate)
    c = add("dwell", "hold the present speed")
    c.add_argument("--seconds", type=float, required=True, metavar="S")
    c = add("profile", "run a segment profile from the present speed")
    c.add_argument("text", metavar="TEXT", help="e.g. hold:3000:5,ramp:4000:500")
    add("estop", "emergency stop (latched until reset)")
    add("reset", "clear a latched e-stop")
    add("pause", "pause the simulator (/rig/pause)")
    add("resume", "resume the simulator (/rig/resume)")
    c = add("step", "advance a paused simulator by N chunks (/rig/step_chunks)")
    c.add_argument("count", type=int, metavar="N")
    add("reset-sim", "rebuild the simulator with the --set overrides and restart at t = 0 (/rig/reset)")
    for c in cmds.choices.values():
        c.set_defaults(func=cmd_cmd)


# ----------------------------------------------------------------------------------------------------------
# Input checks (before any process starts)


def _check_rtf(rtf: float) -> float:
    if not (math.isfinite(rtf) and 0 <= rtf <= MAX_RTF):
        raise ConfigError("--rtf", rtf, f"a real-time factor in [0, {MAX_RTF:g}] (0: as fast as possible)")
    return float(rtf)


def _check_domain(domain: int | None) -> None:
    if domain is not None and not 0 <= domain <= 232:
        raise ConfigError("--domain-id", domain, "a ROS domain id in [0, 232] (1..101 are safe on Linux)")


def profile_text(arg: str) -> str:
    """``default``, a file of segments (one per line or comma-separated, ``#`` comments) or segment text."""
    if arg == "default":
        return DEFAULT_RUN_PROFILE
    path = Path(arg)
    if ":" not in arg or path.is_file():
        try:
            raw = path.read_text(encoding="utf-8")
        except OSError as e:
            raise ConfigError("--profile", arg, f"'default', segment text or a readable file ({e.strerror})"
                              ) from None
        parts = []
        for line in raw.splitlines():
            line = line.split("#", 1)[0]
            parts += [p.strip() for p in line.split(",") if p.strip()]
        if not parts:
            raise ConfigError("--profile", arg, "a file with at least one segment, e.g. hold:2500:20")
        return ",".join(parts)
    return arg


def check_profile(text: str, cfg: RigConfig, start_rpm: float | None = None) -> float:
    """Check the profile as the speed node will (segments, the rig's speed and rate limits); return its
    duration (s)."""
    from .speed import Hold, SpeedProfile, parse_segments
    from .speed_command import SpeedCommand, SpeedCommander, SpeedLimits

    segments = parse_segments(text)
    lim = SpeedLimits.from_config(cfg)
    first = segments[0]
    start = first.speed_rpm if isinstance(first, Hold) else start_rpm
    if start is None:
        raise ConfigError("--profile", text, "a profile starting with a hold segment, e.g. hold:1000:2,...")
    if not (math.isfinite(start) and lim.min_rpm <= start <= lim.max_rpm):
        raise ConfigError("--profile", text, f"a start speed in [{lim.min_rpm:g}, {lim.max_rpm:g}] rpm "
                                             "(solver.min_speed_rpm, solver.max_speed_rpm)")
    result = SpeedCommander(lim, start, 0.0).apply(SpeedCommand("profile", profile=text), 0.0)
    if not result.accepted:
        raise ConfigError("--profile", text, result.reason)
    return SpeedProfile.from_segments(segments, start_rpm=start).duration_s


def _utc_run_dir(root: Path = Path("recordings")) -> Path:
    """``recordings/<YYYYmmddTHHMMSSZ>`` (UTC), with ``-2``, ``-3``... if two runs start in one second."""
    root.mkdir(parents=True, exist_ok=True)
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    for i in range(1, 1000):
        d = root / (stamp if i == 1 else f"{stamp}-{i}")
        try:
            d.mkdir()
            return d
        except FileExistsError:
            continue
    raise RotorRigError(f"cannot create a new run directory under {root}")


def _run_dir(out: Path | None, flag: str) -> Path:
    if out is None:
        return _utc_run_dir()
    bag = out / "bag"
    if out.exists() and not out.is_dir():
        raise ConfigError(flag, str(out), "a directory (created if missing)")
    if bag.exists() and (not bag.is_dir() or any(bag.iterdir())):
        raise ConfigError(flag, str(out), f"a directory without a recording in it ({bag} exists)")
    out.mkdir(parents=True, exist_ok=True)
    return out


def _node_params(args: argparse.Namespace) -> dict[str, object]:
    """Parameters the simulator and the speed node share: config_file and the --set overrides."""
    params: dict[str, object] = {}
    if args.config is not None:
        params["config_file"] = str(Path(args.config).resolve())
    if args.overrides:
        params["overrides"] = list(args.overrides)
    return params


# ----------------------------------------------------------------------------------------------------------
# ROS helpers


def _ros_init(domain: int | None) -> Any:
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
    return rclpy


def _domain_text(domain: int | None) -> str:
    import os

    return str(domain) if domain is not None else os.environ.get("ROS_DOMAIN_ID", "0 (default)")


def _sigterm_as_interrupt() -> None:
    """SIGTERM stops the rig as Ctrl-C does; SIGINT raises KeyboardInterrupt even where the shell started
    us with it ignored (a background job)."""
    def handler(signum, frame):  # noqa: ARG001
        raise _TerminatedError()

    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGINT, signal.default_int_handler)


def _missing(node: Any, need_subs: dict[str, list[str]], need_pubs: dict[str, list[str]],
             clients: dict[str, Any]) -> list[str]:
    """What of the rig the graph does not show yet (node subscriptions / publications, services)."""
    missing = []
    for who, names in need_subs.items():
        for t in names:
            if who not in {i.node_name for i in node.get_subscriptions_info_by_topic(t)}:
                missing.append(f"{who} subscribed to {t}")
    for who, names in need_pubs.items():
        for t in names:
            if who not in {i.node_name for i in node.get_publishers_info_by_topic(t)}:
                missing.append(f"{who} publishing {t}")
    missing += [f"service {name}" for name, c in clients.items() if not c.service_is_ready()]
    return missing


class _Rig:
    """The supervised processes plus a supervisor-side node that watches the graph, /clock and /rig/stats."""

    def __init__(self, sup: Any, node: Any, rclpy: Any) -> None:
        from rotor_rig_msgs.srv import StepChunks
        from std_srvs.srv import Trigger

        from nodes import topics

        self.sup, self.node, self.rclpy = sup, node, rclpy
        self.clock_s = -1.0
        self.stats: list[Any] = []
        node.create_subscription(topics.CLOCK.msgtype, topics.CLOCK.name, self._on_clock, topics.CLOCK.qos)
        node.create_subscription(topics.STATS.msgtype, topics.STATS.name, self.stats.append, topics.STATS.qos)
        self.clients = {"/rig/pause": node.create_client(Trigger, "/rig/pause"),
                        "/rig/resume": node.create_client(Trigger, "/rig/resume"),
                        "/rig/step_chunks": node.create_client(StepChunks, "/rig/step_chunks")}

    def _on_clock(self, msg: Any) -> None:
        self.clock_s = msg.clock.sec + 1e-9 * msg.clock.nanosec

    def check_children(self) -> None:
        dead = self.sup.poll()
        if dead is not None:
            raise RotorRigError(self.sup.failure(dead))

    def spin_until(self, cond: Callable[[], bool], timeout_s: float, what: Callable[[], str] | str) -> None:
        deadline = time.monotonic() + timeout_s
        while not cond():
            self.check_children()
            if time.monotonic() > deadline:
                text = what() if callable(what) else what
                raise RotorRigError(f"timed out after {timeout_s:g} s waiting for {text}")
            self.rclpy.spin_once(self.node, timeout_sec=0.05)

    def call(self, name: str, request: Any, timeout_s: float = 10.0) -> Any:
        future = self.clients[name].call_async(request)
        self.spin_until(future.done, timeout_s, f"the answer of {name}")
        return future.result()


def _bag_counts(bag_dir: Path) -> dict[str, int]:
    """Messages per topic in the bag's metadata.yaml as last committed ({} while there is none)."""
    import yaml

    try:
        info = yaml.safe_load((bag_dir / "metadata.yaml").read_text(encoding="utf-8"))
        topics = info["rosbag2_bagfile_information"]["topics_with_message_count"]
        return {t["topic_metadata"]["name"]: int(t["message_count"]) for t in topics}
    except (OSError, KeyError, TypeError, ValueError, yaml.YAMLError):
        return {}


# ----------------------------------------------------------------------------------------------------------
# rotor-rig run


def cmd_run(args: argparse.Namespace, cfg: RigConfig) -> int:
    rtf = _check_rtf(args.rtf)
    _check_domain(args.domain_id)
    text = profile_text(args.profile)
    duration = check_profile(text, cfg)
    run_dir = _run_dir(args.out, "--out")
    bag_dir = run_dir / "bag"
    _sigterm_as_interrupt()

    from nodes.supervisor import Supervisor

    sup = Supervisor(run_dir / "logs", args.domain_id)
    rclpy = _ros_init(args.domain_id)
    node = rclpy.create_node(f"rotor_rig_run_{random.SystemRandom().randrange(16**6):06x}")
    t_start = time.monotonic()
    timing: dict[str, float] = {}
    try:
        rig = _Rig(sup, node, rclpy)
        common = _node_params(args)
        sup.start(RECORDER, MODULES[RECORDER], {"bag_dir": str(bag_dir), "use_sim_time": True})
        awaited = [RECORDER]
        if args.live_diagnostics:
            sup.start(DIAGNOSTICS, MODULES[DIAGNOSTICS], common)
            awaited.append(DIAGNOSTICS)
        sup.start(SPEED, MODULES[SPEED], {**common, "profile": text})
        sup.start(SIMULATOR, MODULES[SIMULATOR], {**common, "real_time_factor": rtf, "start_paused": True,
                                                  "chunk_s": CHUNK_S, "stats_period_s": STATS_PERIOD_S,
                                                  "await_subscribers": awaited, "stop_at_s": duration})
        _run_profile(rig, bag_dir, duration, rtf, timing)
        _drain(rig, bag_dir, duration)
        codes = sup.stop()
    except (KeyboardInterrupt, _TerminatedError):
        sup.stop()
        print(f"rotor-rig: interrupted; the bag so far is in {bag_dir}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except RotorRigError as e:
        sup.stop()
        print(f"rotor-rig: {e} (logs in {sup.log_dir})", file=sys.stderr)
        for c in sup.children:
            print(sup.tail(c, 5), file=sys.stderr)
        return EXIT_ERROR
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    summary = summarize_bag(bag_dir)
    summary["diagnosis"] = _diagnose(bag_dir, cfg)
    summary.update(run_dir=str(run_dir), bag_dir=str(bag_dir), profile=text, profile_duration_s=duration,
                   target_rtf=rtf, wall_s=timing["wall_s"], total_wall_s=time.monotonic() - t_start,
                   exit_codes=codes)
    summary["achieved_rtf"] = summary["sim_duration_s"] / timing["wall_s"] if timing["wall_s"] > 0 else None
    reasons = []
    if not summary["probes_contiguous"]:
        reasons.append(f"probe blocks not contiguous ({summary['probe_gaps']} gaps)")
    if summary["probe_first_sample_index"] != 0:
        reasons.append(f"the first probe block starts at sample {summary['probe_first_sample_index']}, not 0")
    if summary["sim_duration_s"] + 1e-9 < duration:
        reasons.append(f"the recording covers {summary['sim_duration_s']:.3f} s of the "
                       f"{duration:g}-s profile")
    bad = {k: v for k, v in codes.items() if v != 0}
    if bad:
        reasons.append("nodes did not stop cleanly: " + ", ".join(f"{k} {v}" for k, v in bad.items()))
    summary["ok"] = not reasons
    summary["reason"] = "; ".join(reasons)
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n",
                                          encoding="utf-8")
    if args.json:
        print(json.dumps(summary, indent=2, allow_nan=False))
    else:
        for line in summary_lines(summary):
            print(line)
    if reasons:
        print(f"rotor-rig: run incomplete: {summary['reason']}", file=sys.stderr)
        return EXIT_ERROR
    return EXIT_OK


def _run_profile(rig: _Rig, bag_dir: Path, duration: float, rtf: float, timing: dict[str, float]) -> None:
    """Wait for the rig, resume, follow the sim time to the profile's end (where the simulator pauses itself:
    its ``stop_at_s``)."""
    from std_srvs.srv import Trigger

    from nodes import topics

    from .progress import ProgressBar

    node = rig.node
    recorded = [t.name for t in topics.RECORDED]
    sim_pubs = [topics.CLOCK.name, topics.PROBES.name, topics.GROUND_TRUTH.name, topics.STATS.name]
    need_subs = {RECORDER: recorded, SIMULATOR: [topics.SPEED_TRAJECTORY.name]}
    need_pubs = {SIMULATOR: sim_pubs, SPEED: [topics.SPEED_TRAJECTORY.name]}
    state = {"missing": ["the graph"]}

    def ready() -> bool:
        state["missing"] = _missing(node, need_subs, need_pubs, rig.clients)
        return not state["missing"]

    rig.spin_until(ready, READY_TIMEOUT_S, lambda: "the rig: " + ", ".join(state["missing"]))
    # The graph shows the endpoints; the simulator's /rig/stats in the bag shows its writers matched the
    # recorder's readers, so nothing it publishes from the resume on is lost to discovery.
    rig.spin_until(lambda: _bag_counts(bag_dir).get(topics.STATS.name, 0) > 0, READY_TIMEOUT_S,
                   "the recorder to record the simulator's /rig/stats")
    rig.call("/rig/resume", Trigger.Request())
    t0 = time.monotonic()
    n_resumed = len(rig.stats)
    bar = ProgressBar("rig run (sim s)")
    total = max(1, math.ceil(duration))
    last = {"t": -1.0, "wall": t0}

    def progressed() -> bool:
        now = time.monotonic()
        if rig.clock_s > last["t"]:
            last["t"], last["wall"] = rig.clock_s, now
            bar(min(int(rig.clock_s), total), total)
        # The simulator stopped on an error (it stays up, paused, and says why in SimStats.error).
        stopped = next((st.error for st in rig.stats[n_resumed:] if st.error), "")
        if stopped:
            raise RotorRigError(f"{SIMULATOR}: {stopped}")
        if now - last["wall"] > STALL_TIMEOUT_S:
            log = rig.sup.child(SIMULATOR).last_lines(1)
            raise RotorRigError(f"{SIMULATOR} stopped advancing at t = {max(last['t'], 0):.3f} s"
                                + (f": {log[0].strip()}" if log else ""))
        done = [st for st in rig.stats[n_resumed:] if st.paused and st.sim_time_s >= duration - 1e-9]
        if done:
            timing["wall_s"] = now - t0  # to within a stats period (STATS_PERIOD_S)
        return bool(done)

    try:
        rig.spin_until(progressed, 1e9, "the profile's end")
        bar(total, total)
    finally:
        bar.close()


def _drain(rig: _Rig, bag_dir: Path, duration: float) -> None:
    """Wait until the bag holds every message of each chunk the simulator published (its final
    SimStats.chunks): the probe block, /clock, /rig/speed and /rig/ground_truth. A busy recorder works
    through its subscriptions unevenly, so one topic can trail the others by seconds."""
    from nodes import topics

    n_stats = len(rig.stats)
    rig.spin_until(lambda: len(rig.stats) > n_stats, 10.0, "the simulator's final stats")
    chunks = rig.stats[-1].chunks
    per_chunk = (topics.PROBES.name, topics.CLOCK.name, topics.SPEED.name, topics.GROUND_TRUTH.name)

    def behind() -> bool:
        counts = _bag_counts(bag_dir)
        return any(counts.get(t, 0) < chunks for t in per_chunk)

    deadline = time.monotonic() + DRAIN_TIMEOUT_S
    while behind() and time.monotonic() < deadline:
        rig.check_children()
        rig.rclpy.spin_once(rig.node, timeout_sec=0.2)  # a poll rate: the bag commits once a second


def _diagnose(bag_dir: Path, cfg: RigConfig) -> dict[str, Any]:
    """The diagnostics run on the recording (`rotor-rig diagnose`'s report): the same code as the live node,
    over every recorded sample whatever the host's load."""
    from nodes.bag_io import diagnose_recording, read_rig_bag

    from .cli_diagnose import report

    rec = read_rig_bag(bag_dir)
    revolutions = 0

    def count(features: list) -> None:
        nonlocal revolutions
        revolutions += len(features)

    return report(rec, diagnose_recording(rec, cfg, on_features=count), revolutions)


def summarize_bag(bag_dir: Path) -> dict[str, Any]:
    """Read the bag back with ``mcap`` (and rclpy's deserializer) and summarise it."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message
    from rotor_rig_msgs.msg import ConditionEvent, GroundTruth, ProbeBlock, SimStats, SpeedState

    from nodes import topics

    files = sorted(bag_dir.glob("*.mcap"))
    if not files:
        raise RotorRigError(f"no MCAP file in {bag_dir}")
    counts: dict[str, int] = {t.name: 0 for t in topics.RECORDED}
    first_idx: list[int] = []
    n_per: list[int] = []
    fs = 0.0
    speeds: list[float] = []
    contact = n_truth = 0
    last_stats = None
    events: dict[tuple[str, str, float], dict[str, Any]] = {}  # the diagnostics node's, in their last state
    for path in files:
        with path.open("rb") as f:
            for _schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
                topic = channel.topic
                counts[topic] = counts.get(topic, 0) + 1
                if topic == topics.PROBES.name:
                    b = deserialize_message(message.data, ProbeBlock)
                    first_idx.append(int(b.first_sample_index))
                    n_per.append(int(b.samples_per_channel))
                    fs = float(b.sample_rate_hz)
                elif topic == topics.SPEED.name:
                    speeds.append(deserialize_message(message.data, SpeedState).speed_rpm)
                elif topic == topics.GROUND_TRUTH.name:
                    g = deserialize_message(message.data, GroundTruth)
                    n_truth += 1
                    contact += any(r.in_contact for r in g.rub)
                elif topic == topics.STATS.name:
                    last_stats = deserialize_message(message.data, SimStats)
                elif topic == topics.EVENTS.name:
                    e = deserialize_message(message.data, ConditionEvent)
                    events[(e.condition, e.probe, e.onset_s)] = {
                        "condition": e.condition, "probe": e.probe, "onset_s": e.onset_s,
                        "clear_s": None if math.isnan(e.clear_s) else e.clear_s,
                        "order": None if math.isnan(e.order) else e.order}
    order = sorted(range(len(first_idx)), key=first_idx.__getitem__)
    idx = [first_idx[i] for i in order]
    n = [n_per[i] for i in order]
    gaps = sum(1 for i in range(len(idx) - 1) if idx[i] + n[i] != idx[i + 1])
    span = (idx[-1] + n[-1] - idx[0]) / fs if idx and fs > 0 else 0.0
    per_chunk = (topics.CLOCK.name, topics.SPEED.name, topics.GROUND_TRUTH.name)
    return {
        "messages": counts,
        # Once per chunk like the probe blocks; fewer means a keep-last writer overwrote what the recorder
        # had not yet taken (a loaded host).
        "messages_missing": {t: max(0, len(idx) - counts.get(t, 0)) for t in per_chunk},
        "probe_blocks": len(idx),
        "probes_contiguous": bool(idx) and gaps == 0,
        "probe_gaps": gaps,
        "probe_first_sample_index": idx[0] if idx else None,
        "sim_duration_s": span,
        "speed_min_rpm": min(speeds) if speeds else None,
        "speed_max_rpm": max(speeds) if speeds else None,
        "rub_contact_fraction": contact / n_truth if n_truth else None,
        "late_chunks": int(last_stats.late_chunks) if last_stats is not None else None,
        "late_trajectories": int(last_stats.late_trajectories) if last_stats is not None else None,
        "events": sorted(events.values(), key=lambda e: (e["onset_s"], e["condition"], e["probe"])),
    }


def summary_lines(s: dict[str, Any]) -> list[str]:
    def num(v: Any, fmt: str) -> str:
        return "-" if v is None else format(v, fmt)

    msgs = ", ".join(f"{t} {n}" for t, n in s["messages"].items())
    contig = "yes" if s["probes_contiguous"] else f"no ({s['probe_gaps']} gaps)"
    return [
        f"rig run of {s['profile']}",
        f"simulated {s['sim_duration_s']:.2f} s (profile {s['profile_duration_s']:g} s) in "
        f"{s['wall_s']:.2f} s "
        f"wall: RTF {num(s['achieved_rtf'], '.2f')} (target {s['target_rtf']:g}); "
        f"{s['total_wall_s']:.1f} s with start and stop",
        f"probe blocks: {s['probe_blocks']}, contiguous: {contig}",
        f"speed {num(s['speed_min_rpm'], '.0f')}-{num(s['speed_max_rpm'], '.0f')} rpm; rub contact "
        f"{num(None if s['rub_contact_fraction'] is None else 100 * s['rub_contact_fraction'], '.1f')} % of "
        f"chunks; late chunks {num(s['late_chunks'], 'd')}",
        f"messages: {msgs}",
        f"diagnosis of the recording: {len(s['diagnosis']['events'])} events"
        + (f" (the live node recorded {len(s['events'])})" if s["events"] else "") + "".join(
            f"\n  {e['condition']:<12s} {e['probe']:<9s} onset {e['onset_s']:8.3f} s  clear "
            f"{num(e['clear_s'], '8.3f'):>8s} s" + ("" if e["order"] is None else f"  order {e['order']:.3f}")
            for e in s["diagnosis"]["events"]),
        f"wrote {s['bag_dir']}/ and {s['run_dir']}/summary.json",
    ]


# ----------------------------------------------------------------------------------------------------------
# rotor-rig up


def cmd_up(args: argparse.Namespace, cfg: RigConfig) -> int:
    from .speed_command import SpeedLimits

    rtf = _check_rtf(args.rtf)
    _check_domain(args.domain_id)
    text = profile_text(args.profile) if args.profile is not None else ""
    if text:
        check_profile(text, cfg, start_rpm=args.start_rpm)
    lim = SpeedLimits.from_config(cfg)
    if not (math.isfinite(args.start_rpm) and lim.min_rpm <= args.start_rpm <= lim.max_rpm):
        raise ConfigError("--start-rpm", args.start_rpm, f"a speed in [{lim.min_rpm:g}, {lim.max_rpm:g}] rpm "
                                                         "(solver.min_speed_rpm, solver.max_speed_rpm)")
    record = not args.no_record
    view = bool(args.view or args.view_rrd is not None)
    if not 0 <= args.view_port <= 65535:
        raise ConfigError("--view-port", args.view_port, "a TCP port in [0, 65535] (0: a free one)")
    run_dir = _run_dir(args.record, "--record") if record else Path(tempfile.mkdtemp(prefix="rotor-rig-up-"))
    _sigterm_as_interrupt()

    from nodes.supervisor import Supervisor

    sup = Supervisor(run_dir / "logs", args.domain_id)
    common = _node_params(args)
    speed = {**common, "start_rpm": float(args.start_rpm)}
    if text:
        speed["profile"] = text
    try:
        if record:
            sup.start(RECORDER, MODULES[RECORDER], {"bag_dir": str(run_dir / "bag"), "use_sim_time": True})
        sup.start(DIAGNOSTICS, MODULES[DIAGNOSTICS], common)
        sup.start(SPEED, MODULES[SPEED], speed)
        sup.start(SIMULATOR, MODULES[SIMULATOR], {**common, "real_time_factor": rtf, "chunk_s": CHUNK_S,
                                                  "await_subscribers": [RECORDER] if record else []})
        url = _start_viewer(sup, args, common) if view else None
        for c in sup.children:
            print(f"{c.name} pid {c.pid}, log {c.log_path}", flush=True)
        _wait_up_ready(sup, args.domain_id, record, viewer=view)
        where = f"recording into {run_dir / 'bag'}" if record else "not recording"
        print(f"rig up on ROS_DOMAIN_ID {_domain_text(args.domain_id)}, {where}; Ctrl-C stops it", flush=True)
        if url:
            print(f"Rerun web viewer: {url}", flush=True)
        if args.view_rrd is not None:
            print(f"Rerun stream recorded into {args.view_rrd}", flush=True)
        while True:
            dead = sup.poll()
            if dead is not None:
                reason = sup.failure(dead)
                sup.stop()
                print(f"rotor-rig: {reason}", file=sys.stderr)
                for c in sup.children:
                    print(sup.tail(c, 5), file=sys.stderr)
                return EXIT_ERROR
            time.sleep(0.2)  # poll rate of the children
    except (KeyboardInterrupt, _TerminatedError):
        codes = sup.stop()
        bad = ", ".join(f"{k} {v}" for k, v in codes.items() if v != 0)
        print("rotor-rig: rig stopped" + (f" (exit codes: {bad})" if bad else ""), file=sys.stderr)
        return EXIT_INTERRUPTED
    except RotorRigError:
        sup.stop()
        raise
    except BaseException:
        sup.stop()
        raise


def _start_viewer(sup: Any, args: argparse.Namespace, common: dict[str, object]) -> str | None:
    """Start the viewer node (``--view``: serving the web viewer; ``--view-rrd``: into a file); return the
    web viewer's URL (None without ``--view``)."""
    from .view.web import free_port, view_url

    params: dict[str, object] = dict(common)
    url = None
    if args.view:
        web_port, grpc_port = args.view_port or free_port(), free_port()
        params.update(serve_web=True, web_port=web_port, grpc_port=grpc_port)
        url = view_url(web_port, grpc_port)
    if args.view_rrd is not None:
        Path(args.view_rrd).parent.mkdir(parents=True, exist_ok=True)
        params["rrd"] = str(Path(args.view_rrd).resolve())
    sup.start(VIEWER, MODULES[VIEWER], params)
    return url


def _wait_up_ready(sup: Any, domain: int | None, record: bool, viewer: bool = False) -> None:
    from nodes import topics

    rclpy = _ros_init(domain)
    node = rclpy.create_node(f"rotor_rig_up_{random.SystemRandom().randrange(16**6):06x}")
    try:
        rig = _Rig(sup, node, rclpy)
        need_subs = {SPEED: [topics.SPEED_COMMAND.name], SIMULATOR: [topics.SPEED_TRAJECTORY.name]}
        if record:
            need_subs[RECORDER] = [t.name for t in topics.RECORDED]
        if viewer:
            need_subs[VIEWER] = [topics.PROBES.name, topics.KEYPHASOR.name]
        need_pubs = {SIMULATOR: [topics.PROBES.name], SPEED: [topics.SPEED_STATUS.name]}
        state = {"missing": ["the graph"]}

        def ready() -> bool:
            state["missing"] = _missing(node, need_subs, need_pubs, rig.clients)
            return not state["missing"]

        rig.spin_until(ready, READY_TIMEOUT_S, lambda: "the rig: " + ", ".join(state["missing"]))
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


# ----------------------------------------------------------------------------------------------------------
# rotor-rig cmd


SERVICES = {"pause": "/rig/pause", "resume": "/rig/resume", "step": "/rig/step_chunks",
            "reset-sim": "/rig/reset"}


def cmd_cmd(args: argparse.Namespace, cfg: RigConfig) -> int:  # noqa: ARG001
    _check_domain(args.domain_id)
    if not (math.isfinite(args.timeout) and args.timeout > 0):
        raise ConfigError("--timeout", args.timeout, "a time > 0 (s)")
    name = args.rig_command
    if name == "step" and not 1 <= args.count <= 100_000:
        raise ConfigError("N", args.count, "a number of chunks in [1, 100000]")
    rclpy = _ros_init(args.domain_id)
    node = rclpy.create_node(f"rotor_rig_cmd_{random.SystemRandom().randrange(16**6):06x}")
    try:
        if name in SERVICES:
            return _call_service(rclpy, node, args)
        return _send_command(rclpy, node, args)
    except KeyboardInterrupt:
        print("rotor-rig: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def _spin_for(rclpy: Any, node: Any, cond: Callable[[], bool], deadline: float) -> bool:
    while not cond():
        if time.monotonic() > deadline:
            return False
        rclpy.spin_once(node, timeout_sec=0.02)
    return True


def _no_answer(what: str, args: argparse.Namespace) -> RotorRigError:
    return RotorRigError(f"no answer from {what} within {args.timeout:g} s on ROS_DOMAIN_ID "
                         f"{_domain_text(args.domain_id)}: is the rig up (rotor-rig up)?")


def _call_service(rclpy: Any, node: Any, args: argparse.Namespace) -> int:
    from rotor_rig_msgs.srv import Reset, StepChunks
    from std_srvs.srv import Trigger

    name = args.rig_command
    srv = SERVICES[name]
    if name == "step":
        client, req = node.create_client(StepChunks, srv), StepChunks.Request(count=args.count)
    elif name == "reset-sim":
        client, req = node.create_client(Reset, srv), Reset.Request(overrides=list(args.overrides))
    else:
        client, req = node.create_client(Trigger, srv), Trigger.Request()
    deadline = time.monotonic() + args.timeout
    if not _spin_for(rclpy, node, client.service_is_ready, deadline):
        raise _no_answer(f"{SIMULATOR} ({srv})", args)
    future = client.call_async(req)
    if not _spin_for(rclpy, node, future.done, deadline):
        raise _no_answer(f"{SIMULATOR} ({srv})", args)
    resp = future.result()
    if resp.success:
        print(f"{name}: {resp.message}")
        return EXIT_OK
    print(f"rotor-rig: {name} refused: {resp.message}", file=sys.stderr)
    return EXIT_USAGE


def _send_command(rclpy: Any, node: Any, args: argparse.Namespace) -> int:
    from rclpy.qos import QoSProfile
    from rotor_rig_msgs.msg import SpeedCommand

    from nodes import topics

    name = args.rig_command
    cmd_id = random.SystemRandom().randint(1, 2**32 - 1)
    msg = SpeedCommand(command=name, id=cmd_id)
    if name == "goto":
        msg.target_rpm, msg.rate_rpm_per_s = args.to_rpm, args.rate
    elif name in ("runup", "coastdown"):
        msg.from_rpm, msg.to_rpm, msg.rate_rpm_per_s = args.from_rpm, args.to_rpm, args.rate
    elif name == "dwell":
        msg.duration_s = args.seconds
    elif name == "profile":
        msg.profile = args.text
    statuses: list[Any] = []
    status_qos = QoSProfile(depth=50, durability=topics.SPEED_STATUS.qos.durability)
    st, ct = topics.SPEED_STATUS, topics.SPEED_COMMAND
    node.create_subscription(st.msgtype, st.name, statuses.append, status_qos)
    pub = node.create_publisher(ct.msgtype, ct.name, ct.qos)
    deadline = time.monotonic() + args.timeout
    # Matched with every subscriber the graph shows (the speed node, a recorder), and the latched status
    # received, so the answer is the first status after it.
    def matched() -> bool:
        n = pub.get_subscription_count()
        return n > 0 and n >= node.count_subscribers(ct.name) and len(statuses) > 0

    ok = _spin_for(rclpy, node, matched, deadline)
    if not ok:
        raise _no_answer(f"{SPEED} (/rig/speed_command, /rig/speed_status)", args)
    n_before = len(statuses)
    pub.publish(msg)
    answer: list[Any] = []

    def answered() -> bool:
        answer.extend(s for s in statuses[n_before:] if s.command_id == cmd_id)
        return bool(answer)

    if not _spin_for(rclpy, node, answered, deadline):
        raise _no_answer(f"{SPEED} (/rig/speed_status)", args)
    from rclpy.duration import Duration

    pub.wait_for_all_acked(Duration(seconds=1.0))  # the recorder has it too before we go
    s = answer[0]
    if not s.accepted:
        print(f"rotor-rig: {name} rejected: {s.reason}", file=sys.stderr)
        return EXIT_USAGE
    active = s.active_command or "idle"
    print(f"{name} accepted (id {cmd_id}): active {active}, setpoint {s.setpoint_rpm:g} rpm")
    return EXIT_OK

