"""``rotor-rig run``: the main job on the ROS rig, a speed profile fast-forwarded, recorded, read back,
diagnosed and summarised (the helpers it shares with ``up`` and ``cmd`` are in `rotor_rig.cli.rig`)."""

from __future__ import annotations

import argparse
import json
import math
import random
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...bag.reader import committed_counts
from ...config import RigConfig
from ...errors import ConfigError, RotorRigError
from .._common import EXIT_ERROR, EXIT_INTERRUPTED, EXIT_OK, check_domain, fault_schedule
from .options import check_profile, check_rtf, prepare_run_dir, profile_text, write_faults, write_profile
from .ros import (
    CHUNK_S,
    DIAGNOSTICS,
    DRAIN_TIMEOUT_S,
    MODULES,
    READY_TIMEOUT_S,
    RECORDER,
    SIMULATOR,
    SPEED,
    STALL_TIMEOUT_S,
    STATS_PERIOD_S,
    RigWatcher,
    TerminatedError,
    graph_gaps,
    node_params,
    ros_init,
    sigterm_as_interrupt,
)

if TYPE_CHECKING:
    from ...recording import RigRecording

# ----------------------------------------------------------------------------------------------------------
# rotor-rig run


def run_rig_job(args: argparse.Namespace, cfg: RigConfig) -> int:
    """The main job (module docstring)."""
    rtf = check_rtf(args.rtf)
    check_domain(args.domain_id)
    text = profile_text(args.profile)
    duration = check_profile(text, cfg)
    faults = fault_schedule(args.faults, cfg)
    user_nodes = check_node_commands(args.nodes)
    event_topics = check_event_topics(args.events_topics)
    run_dir = prepare_run_dir(args.out, "--out")
    bag_dir = run_dir / "bag"
    sigterm_as_interrupt()

    from nodes.supervisor import Supervisor

    sup = Supervisor(run_dir / "logs", args.domain_id)
    rclpy = ros_init(args.domain_id)
    node = rclpy.create_node(f"rotor_rig_run_{random.SystemRandom().randrange(16**6):06x}")
    t_start = time.monotonic()
    timing: dict[str, float] = {}
    try:
        rig = RigWatcher(sup, node, rclpy)
        common = node_params(args)
        # The simulator runs the start faults, the recorder stores them with the machine.
        with_faults = {**common, "faults_file": write_faults(run_dir, faults)} if faults else common
        recorder = {**with_faults, "bag_dir": str(bag_dir), "use_sim_time": True}
        if event_topics:
            recorder["event_topics"] = event_topics
        sup.start(RECORDER, MODULES[RECORDER], recorder)
        for name, command in user_nodes:
            sup.start_command(name, command)
        awaited = [RECORDER]
        if args.live_diagnostics:
            sup.start(DIAGNOSTICS, MODULES[DIAGNOSTICS], common)
            awaited.append(DIAGNOSTICS)
        sup.start(SPEED, MODULES[SPEED], {**common, "profile_file": write_profile(run_dir, text)})
        sup.start(SIMULATOR, MODULES[SIMULATOR], {**with_faults, "real_time_factor": rtf,
                                                  "start_paused": True, "chunk_s": CHUNK_S,
                                                  "stats_period_s": STATS_PERIOD_S,
                                                  "await_subscribers": awaited, "stop_at_s": duration})
        _run_profile(rig, bag_dir, duration, rtf, timing, len(user_nodes))
        _drain(rig, bag_dir, duration)
        codes = sup.stop()
    except (KeyboardInterrupt, TerminatedError):
        sup.stop()
        print(f"rotor-rig: interrupted; the bag so far is in {bag_dir}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except RotorRigError as e:
        sup.stop()
        print(f"rotor-rig: {e} (logs in {sup.log_dir})", file=sys.stderr)
        for c in sup.children:
            print(sup.tail(c, 5), file=sys.stderr)
        return EXIT_ERROR
    except BaseException:
        sup.stop()  # whatever went wrong (a failed process start, say), leave no node behind
        raise
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    from nodes import topics

    from ...recording import read_recording, run_summary

    rec = read_recording(bag_dir)  # one pass serves the summary and the diagnosis
    summary = run_summary(rec, [t.name for t in topics.RECORDED])
    summary["diagnosis"] = _diagnose(rec, cfg)
    summary.update(run_dir=str(run_dir), bag_dir=str(bag_dir), profile=text, profile_duration_s=duration,
                   faults=faults.text(), target_rtf=rtf, wall_s=timing["wall_s"],
                   total_wall_s=time.monotonic() - t_start, exit_codes=codes)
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


def check_node_commands(commands: list[str]) -> list[tuple[str, str]]:
    """``--node``: (process name, command) of each, ``user_node_1``, ...; a command that does not parse or
    whose program is not found exits 2."""
    import shlex
    import shutil

    out = []
    for i, command in enumerate(commands, start=1):
        try:
            argv = shlex.split(command)
        except ValueError as e:
            raise ConfigError("--node", command, f"a command line ({e})") from None
        if not argv or shutil.which(argv[0]) is None:
            raise ConfigError("--node", command, "a command line whose program exists (on PATH or a path)")
        out.append((f"user_node_{i}", command))
    return out


def check_event_topics(names: list[str]) -> list[str]:
    """``--events-topic``: absolute ROS topic names (letters, digits, _ and /), not a rig topic."""
    import re

    from nodes import topics

    rig = {t.name for t in topics.RECORDED}
    for name in names:
        if not re.fullmatch(r"(/[A-Za-z_][A-Za-z0-9_]*)+", name) or name in rig:
            raise ConfigError("--events-topic", name, "an absolute topic name such as /my_detector/events, "
                              "not a rig topic (those are recorded anyway)")
    return list(dict.fromkeys(names))


def _announced(node, name: str, namespace: str) -> bool:
    """Whether the graph shows any writer of node ``name`` (False for a node that has just gone)."""
    try:
        return bool(node.get_publisher_names_and_types_by_node(name, namespace))
    except Exception:  # rclpy's NodeNameNonExistentError: it left the graph between the two calls
        return False


def _run_profile(rig: RigWatcher, bag_dir: Path, duration: float, rtf: float,
                 timing: dict[str, float], user_nodes: int = 0) -> None:
    """Wait for the rig (and the ``user_nodes`` more nodes of ``--node`` in the graph), resume, follow the
    sim time to the profile's end (where the simulator pauses itself: its ``stop_at_s``)."""
    from std_srvs.srv import Trigger

    from nodes import topics

    from ...progress import ProgressBar

    node = rig.node
    recorded = [t.name for t in topics.RECORDED]
    sim_pubs = [topics.CLOCK.name, topics.PROBES.name, topics.GROUND_TRUTH.name, topics.STATS.name]
    need_subs = {RECORDER: recorded, SIMULATOR: [topics.SPEED_TRAJECTORY.name]}
    need_pubs = {SIMULATOR: sim_pubs, SPEED: [topics.SPEED_TRAJECTORY.name]}
    state = {"missing": ["the graph"]}

    ours = {node.get_name(), *MODULES}

    def ready() -> bool:
        state["missing"] = graph_gaps(node, need_subs, need_pubs, rig.clients)
        others = [(n, ns) for n, ns in node.get_node_names_and_namespaces() if n not in ours]
        if len(others) < user_nodes:
            state["missing"].append(f"the --node processes' nodes ({len(others)} of {user_nodes} up)")
        # A node's name reaches the graph apart from its endpoints; until they have (its /rosout writer at
        # least: a node announces them together), the simulator cannot match the subscriptions it may have,
        # and a volatile reader misses what came before (a detector node heard nothing of a short run).
        silent = [n for n, ns in others if not _announced(node, n, ns)]
        if silent:
            state["missing"].append("the endpoints of " + ", ".join(silent))
        return not state["missing"]

    rig.spin_until(ready, READY_TIMEOUT_S, lambda: "the rig: " + ", ".join(state["missing"]))
    # The graph shows the endpoints; the simulator's /rig/stats in the bag shows its writers matched the
    # recorder's readers, so nothing it publishes from the resume on is lost to discovery.
    rig.spin_until(lambda: committed_counts(bag_dir).get(topics.STATS.name, 0) > 0, READY_TIMEOUT_S,
                   "the recorder to record the simulator's /rig/stats")
    # The simulator answers once its start is computed: on the first run after an install (or a change of the
    # kernel) numba compiles it then, for seconds to minutes on a loaded machine.
    rig.call("/rig/resume", Trigger.Request(), timeout_s=READY_TIMEOUT_S)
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


def _drain(rig: RigWatcher, bag_dir: Path, duration: float) -> None:
    """Wait until the bag holds every message of each chunk the simulator published (its final
    SimStats.chunks): the probe block, /clock, /rig/speed and /rig/ground_truth. A busy recorder works
    through its subscriptions unevenly, so one topic can trail the others by seconds."""
    from nodes import topics

    n_stats = len(rig.stats)
    rig.spin_until(lambda: len(rig.stats) > n_stats, 10.0, "the simulator's final stats")
    chunks = rig.stats[-1].chunks
    per_chunk = (topics.PROBES.name, topics.CLOCK.name, topics.SPEED.name, topics.GROUND_TRUTH.name)

    def behind() -> bool:
        counts = committed_counts(bag_dir)
        return any(counts.get(t, 0) < chunks for t in per_chunk)

    deadline = time.monotonic() + DRAIN_TIMEOUT_S
    while behind() and time.monotonic() < deadline:
        rig.check_children()
        rig.rclpy.spin_once(rig.node, timeout_sec=0.2)  # a poll rate: the bag commits once a second


def _diagnose(rec: RigRecording, cfg: RigConfig) -> dict[str, Any]:
    """The diagnostics run on the recording (`rotor-rig diagnose`'s report): the same code as the live node,
    over every recorded sample whatever the host's load."""
    from ...recording import diagnose_recording
    from ..diagnose import report

    revolutions = 0

    def count(features: list) -> None:
        nonlocal revolutions
        revolutions += len(features)

    return report(rec, diagnose_recording(rec, cfg, on_features=count), revolutions)


def summary_lines(s: dict[str, Any]) -> list[str]:
    from ...speed_command import excerpt

    def num(v: Any, fmt: str) -> str:
        return "-" if v is None else format(v, fmt)

    msgs = ", ".join(f"{t} {n}" for t, n in s["messages"].items())
    contig = "yes" if s["probes_contiguous"] else f"no ({s['probe_gaps']} gaps)"
    faults = [f"faults {excerpt(s['faults'], 200)}"] if s.get("faults") else []
    return [
        f"rig run of {excerpt(s['profile'], 200)}",  # a 10 000-segment profile is in summary.json whole
        *faults,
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
