"""``rotor-rig up``: the rig (simulator, speed-command node, diagnostics and, unless ``--no-record``, the
recorder; the viewer with ``--view``) as processes until Ctrl-C or a node dies.
"""

from __future__ import annotations

import argparse
import math
import random
import sys
import tempfile
from pathlib import Path
from typing import Any

from ...config import RigConfig
from ...errors import ConfigError
from ...output_paths import check_output_file
from .._common import EXIT_ERROR, EXIT_INTERRUPTED, check_domain, check_port, fault_schedule
from .options import check_profile, check_rtf, prepare_run_dir, profile_text, write_faults, write_profile
from .ros import (
    CHUNK_S,
    DIAGNOSTICS,
    MODULES,
    READY_TIMEOUT_S,
    RECORDER,
    SIMULATOR,
    SPEED,
    VIEWER,
    RigWatcher,
    TerminatedError,
    domain_text,
    graph_gaps,
    node_params,
    ros_init,
    sigterm_as_interrupt,
)


def bring_up_rig(args: argparse.Namespace, cfg: RigConfig) -> int:
    from ...speed_command import SpeedLimits

    rtf = check_rtf(args.rtf)
    check_domain(args.domain_id)
    text = profile_text(args.profile) if args.profile is not None else ""
    if text:
        check_profile(text, cfg, start_rpm=args.start_rpm)
    lim = SpeedLimits.from_config(cfg)
    if not (math.isfinite(args.start_rpm) and lim.min_rpm <= args.start_rpm <= lim.max_rpm):
        raise ConfigError("--start-rpm", args.start_rpm, f"a speed in [{lim.min_rpm:g}, {lim.max_rpm:g}] rpm "
                                                         "(solver.min_speed_rpm, solver.max_speed_rpm)")
    faults = fault_schedule(args.faults, cfg)
    record = not args.no_record
    view = bool(args.view or args.view_rrd is not None)
    if args.view_rrd is not None:
        check_output_file(args.view_rrd, "--view-rrd")
    check_port(args.view_port, "--view-port")
    if record:
        run_dir = prepare_run_dir(args.record, "--record")
    else:
        run_dir = Path(tempfile.mkdtemp(prefix="rotor-rig-up-"))
    sigterm_as_interrupt()

    from nodes.supervisor import Supervisor

    sup = Supervisor(run_dir / "logs", args.domain_id)
    common = node_params(args)
    # The simulator runs the start faults, the recorder stores them with the machine.
    with_faults = {**common, "faults_file": write_faults(run_dir, faults)} if faults else common
    speed: dict[str, object] = {**common, "start_rpm": float(args.start_rpm)}
    if text:
        speed["profile_file"] = write_profile(run_dir, text)
    rig: RigWatcher | None = None
    try:
        if record:
            # The recorder gets the simulator's configuration, to store it in the bag (the machine).
            sup.start(RECORDER, MODULES[RECORDER],
                      {**with_faults, "bag_dir": str(run_dir / "bag"), "use_sim_time": True})
        sup.start(DIAGNOSTICS, MODULES[DIAGNOSTICS], common)
        sup.start(SPEED, MODULES[SPEED], speed)
        sup.start(SIMULATOR, MODULES[SIMULATOR], {**with_faults, "real_time_factor": rtf, "chunk_s": CHUNK_S,
                                                  "await_subscribers": [RECORDER] if record else []})
        url = _start_viewer(sup, args, common) if view else None
        for c in sup.children:
            print(f"{c.name} pid {c.pid}, log {c.log_path}", flush=True)
        rig = _wait_up_ready(sup, args.domain_id, record, viewer=view)
        where = f"recording into {run_dir / 'bag'}" if record else "not recording"
        print(f"rig up on ROS_DOMAIN_ID {domain_text(args.domain_id)}, {where}; Ctrl-C stops it", flush=True)
        if url:
            print(f"Rerun web viewer: {url}", flush=True)
        if args.view_rrd is not None:
            print(f"Rerun stream recorded into {args.view_rrd}", flush=True)
        reported = ""
        while True:
            dead = sup.poll()
            if dead is not None:
                reason = sup.failure(dead)
                sup.stop()
                print(f"rotor-rig: {reason}", file=sys.stderr)
                for c in sup.children:
                    print(sup.tail(c, 5), file=sys.stderr)
                return EXIT_ERROR
            rig.rclpy.spin_once(rig.node, timeout_sec=0.2)  # also the poll rate of the children
            # A simulation that stopped (diverged, say) leaves the node up and paused: say so, once per
            # stop (a /rig/reset clears it).
            for st in rig.stats:
                if st.error and st.error != reported:
                    print(f"rotor-rig: {SIMULATOR}: {st.error}", file=sys.stderr, flush=True)
                reported = st.error
            rig.stats.clear()
    except (KeyboardInterrupt, TerminatedError):
        codes = sup.stop()
        bad = ", ".join(f"{k} {v}" for k, v in codes.items() if v != 0)
        print("rotor-rig: rig stopped" + (f" (exit codes: {bad})" if bad else ""), file=sys.stderr)
        return EXIT_INTERRUPTED
    except BaseException:
        sup.stop()
        raise
    finally:
        if rig is not None:
            rig.close()


def _start_viewer(sup: Any, args: argparse.Namespace, common: dict[str, object]) -> str | None:
    """Start the viewer node (``--view``: serving the web viewer; ``--view-rrd``: into a file); return the
    web viewer's URL (None without ``--view``)."""
    from ...view.web import free_port, view_url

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


def _wait_up_ready(sup: Any, domain: int | None, record: bool, viewer: bool = False) -> RigWatcher:
    """Wait until the graph shows the rig; return the supervisor-side node (it then watches /rig/stats)."""
    from nodes import topics

    rclpy = ros_init(domain)
    node = rclpy.create_node(f"rotor_rig_up_{random.SystemRandom().randrange(16**6):06x}")
    try:
        rig = RigWatcher(sup, node, rclpy, watch_clock=False)
        need_subs = {SPEED: [topics.SPEED_COMMAND.name],
                     SIMULATOR: [topics.SPEED_TRAJECTORY.name, topics.FAULT_COMMAND.name]}
        if record:
            need_subs[RECORDER] = [t.name for t in topics.RECORDED]
        if viewer:
            need_subs[VIEWER] = [topics.PROBES.name, topics.KEYPHASOR.name]
        need_pubs = {SIMULATOR: [topics.PROBES.name], SPEED: [topics.SPEED_STATUS.name]}
        state = {"missing": ["the graph"]}

        def ready() -> bool:
            state["missing"] = graph_gaps(node, need_subs, need_pubs, rig.clients)
            return not state["missing"]

        rig.spin_until(ready, READY_TIMEOUT_S, lambda: "the rig: " + ", ".join(state["missing"]))
    except BaseException:
        node.destroy_node()
        rclpy.try_shutdown()
        raise
    return rig

