"""``rotor-rig up | cmd | run``: the ROS 2 rig from the shell (the nodes of ``nodes/`` as processes).

This module holds the parsers, the input checks, the ROS helpers the three share and ``up``; ``run`` is in
`rotor_rig.cli.rig.run`, ``cmd`` in `rotor_rig.cli.rig.cmd`.

``up`` runs the rig (simulator, speed-command node and, unless ``--no-record``, the recorder) until Ctrl-C or
a node dies; ``cmd`` sends one speed command or simulator service call to a running rig and prints its answer;
``run`` is the main job: a whole speed profile, fast-forwarded, recorded, read back and summarised.

rclpy and ``nodes`` are imported inside the command functions only: ``rotor_rig`` stays the ROS-free library.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import math
import random
import signal
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ...config import RigConfig
from ...errors import ConfigError, RotorRigError
from ...output_paths import check_output_dir, check_output_file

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
EXIT_OK, EXIT_ERROR, EXIT_USAGE, EXIT_DIVERGED, EXIT_INTERRUPTED = 0, 1, 2, 3, 130  # as rotor_rig.cli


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


PROFILE_HELP = "'default', segment text such as hold:2500:20,ramp:6000:1000, or a file of segments"
MAX_PATH_CHARS = 4096  # PATH_MAX: longer text is never a file name


def profile_text(arg: str) -> str:
    """``default``, a file of segments (one per line or comma-separated, ``#`` comments) or segment text.

    Text that names an existing file is read as one; other text holding ``:`` or ``,`` is segment text
    (checked by `check_profile`); anything else is refused here, naming ``--profile`` and what is wrong.
    """
    from ...speed_command import excerpt

    if arg == "default":
        return DEFAULT_RUN_PROFILE
    if not arg.strip():
        raise ConfigError("--profile", arg, f"empty: {PROFILE_HELP}")
    path = Path(arg)
    if _is_file(path, arg):
        try:
            raw = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            why = e.strerror if isinstance(e, OSError) else "not UTF-8 text"
            raise ConfigError("--profile", arg, f"a readable file of segments ({why})") from None
        parts = []
        for line in raw.splitlines():
            line = line.split("#", 1)[0]
            parts += [p.strip() for p in line.split(",") if p.strip()]
        if not parts:
            raise ConfigError("--profile", arg, "a file with at least one segment, e.g. hold:2500:20 (it has "
                                                "none)")
        return ",".join(parts)
    if ":" in arg or "," in arg:
        return arg
    if len(arg) <= MAX_PATH_CHARS and path.is_dir():
        raise ConfigError("--profile", arg, f"a file, not a directory: {PROFILE_HELP}")
    raise ConfigError("--profile", excerpt(arg), f"neither segment text nor an existing file: {PROFILE_HELP}")


def _is_file(path: Path, arg: str) -> bool:
    """Whether ``arg`` names an existing file; text too long for a path (ENAMETOOLONG) or with a NUL does
    not."""
    if len(arg) > MAX_PATH_CHARS:
        return False
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


def check_profile(text: str, cfg: RigConfig, start_rpm: float | None = None) -> float:
    """Check the profile as the speed node will (segments, the rig's speed and rate limits); return its
    duration (s)."""
    from ...speed import Hold, SpeedProfile
    from ...speed_command import SpeedCommand, SpeedCommander, SpeedLimits, excerpt, parse_profile

    segments = parse_profile(text, "--profile")
    lim = SpeedLimits.from_config(cfg)
    first = segments[0]
    start = first.speed_rpm if isinstance(first, Hold) else start_rpm
    if start is None:
        raise ConfigError("--profile", excerpt(text), "a profile starting with a hold segment, e.g. "
                                                      "hold:1000:2,...")
    if not (math.isfinite(start) and lim.min_rpm <= start <= lim.max_rpm):
        raise ConfigError("--profile", excerpt(text), f"a start speed in [{lim.min_rpm:g}, {lim.max_rpm:g}] "
                                                      "rpm (solver.min_speed_rpm, solver.max_speed_rpm)")
    result = SpeedCommander(lim, start, 0.0).apply(SpeedCommand("profile", profile=text), 0.0)
    if not result.accepted:
        raise ConfigError("--profile", excerpt(text), result.reason)
    return SpeedProfile.from_segments(segments, start_rpm=start).duration_s


def write_profile(run_dir: Path, text: str) -> str:
    """Write the profile to ``run_dir/profile.txt`` for the speed node's ``profile_file`` parameter; return
    its absolute path. A file, not a ``-p profile:=...`` argument: a long profile passes validation but
    exceeds the kernel's limit on one argument (``[Errno 7] Argument list too long``)."""
    path = (run_dir / "profile.txt").resolve()
    path.write_text(text + "\n", encoding="utf-8")
    return str(path)


def _utc_run_dir(root: Path = Path("recordings")) -> Path:
    """``recordings/<YYYYmmddTHHMMSSZ>`` (UTC), with ``-2``, ``-3``... if two runs start in one second."""
    from .. import _new_run_dir

    return _new_run_dir(root, _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%SZ"))


def _run_dir(out: Path | None, flag: str) -> Path:
    """The run directory ``out`` (default ``recordings/<UTC time>``), created; checked first so that a path
    that cannot be written is a ConfigError naming ``flag``, not a bare ``[Errno 20]``."""
    if out is None:
        check_output_dir(Path("recordings"), flag)
        return _utc_run_dir()
    bag = out / "bag"
    check_output_dir(out, flag)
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

    def __init__(self, sup: Any, node: Any, rclpy: Any, watch_clock: bool = True) -> None:
        from rotor_rig_msgs.srv import StepChunks
        from std_srvs.srv import Trigger

        from nodes import convert, topics

        self.sup, self.node, self.rclpy = sup, node, rclpy
        self._stamp_s = convert.stamp_s
        self.clock_s = -1.0
        self.stats: list[Any] = []
        if watch_clock:  # `up` does without: at rtf 0 /clock comes faster than it would care to read
            node.create_subscription(topics.CLOCK.msgtype, topics.CLOCK.name, self._on_clock,
                                     topics.CLOCK.qos)
        node.create_subscription(topics.STATS.msgtype, topics.STATS.name, self.stats.append, topics.STATS.qos)
        self.clients = {"/rig/pause": node.create_client(Trigger, "/rig/pause"),
                        "/rig/resume": node.create_client(Trigger, "/rig/resume"),
                        "/rig/step_chunks": node.create_client(StepChunks, "/rig/step_chunks")}

    def _on_clock(self, msg: Any) -> None:
        self.clock_s = self._stamp_s(msg.clock)

    def close(self) -> None:
        """Destroy the node and shut rclpy down."""
        self.node.destroy_node()
        self.rclpy.try_shutdown()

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


def cmd_run(args: argparse.Namespace, cfg: RigConfig) -> int:
    from .run import run

    return run(args, cfg)


def cmd_cmd(args: argparse.Namespace, cfg: RigConfig) -> int:
    from .cmd import run

    return run(args, cfg)


# ----------------------------------------------------------------------------------------------------------
# rotor-rig up


def cmd_up(args: argparse.Namespace, cfg: RigConfig) -> int:
    from ...speed_command import SpeedLimits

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
    if args.view_rrd is not None:
        check_output_file(args.view_rrd, "--view-rrd")
    if not 0 <= args.view_port <= 65535:
        raise ConfigError("--view-port", args.view_port, "a TCP port in [0, 65535] (0: a free one)")
    run_dir = _run_dir(args.record, "--record") if record else Path(tempfile.mkdtemp(prefix="rotor-rig-up-"))
    _sigterm_as_interrupt()

    from nodes.supervisor import Supervisor

    sup = Supervisor(run_dir / "logs", args.domain_id)
    common = _node_params(args)
    speed: dict[str, object] = {**common, "start_rpm": float(args.start_rpm)}
    if text:
        speed["profile_file"] = write_profile(run_dir, text)
    rig: _Rig | None = None
    try:
        if record:
            # The recorder gets the simulator's configuration, to store it in the bag (the machine).
            sup.start(RECORDER, MODULES[RECORDER],
                      {**common, "bag_dir": str(run_dir / "bag"), "use_sim_time": True})
        sup.start(DIAGNOSTICS, MODULES[DIAGNOSTICS], common)
        sup.start(SPEED, MODULES[SPEED], speed)
        sup.start(SIMULATOR, MODULES[SIMULATOR], {**common, "real_time_factor": rtf, "chunk_s": CHUNK_S,
                                                  "await_subscribers": [RECORDER] if record else []})
        url = _start_viewer(sup, args, common) if view else None
        for c in sup.children:
            print(f"{c.name} pid {c.pid}, log {c.log_path}", flush=True)
        rig = _wait_up_ready(sup, args.domain_id, record, viewer=view)
        where = f"recording into {run_dir / 'bag'}" if record else "not recording"
        print(f"rig up on ROS_DOMAIN_ID {_domain_text(args.domain_id)}, {where}; Ctrl-C stops it", flush=True)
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
    except (KeyboardInterrupt, _TerminatedError):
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


def _wait_up_ready(sup: Any, domain: int | None, record: bool, viewer: bool = False) -> _Rig:
    """Wait until the graph shows the rig; return the supervisor-side node (it then watches /rig/stats)."""
    from nodes import topics

    rclpy = _ros_init(domain)
    node = rclpy.create_node(f"rotor_rig_up_{random.SystemRandom().randrange(16**6):06x}")
    try:
        rig = _Rig(sup, node, rclpy, watch_clock=False)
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
    except BaseException:
        node.destroy_node()
        rclpy.try_shutdown()
        raise
    return rig
