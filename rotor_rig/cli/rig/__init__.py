"""``rotor-rig up | run | cmd``: the ROS 2 rig from the shell (the nodes of ``nodes/`` as processes).

``up`` runs the rig (simulator, speed-command node and, unless ``--no-record``, the recorder) until Ctrl-C or
a node dies (`rotor_rig.cli.rig.up`); ``cmd`` sends one speed command or simulator service call to a running
rig and prints its answer (`rotor_rig.cli.rig.cmd`; ``cmd fault``, a live fault, in
`rotor_rig.cli.rig.fault_cmd`); ``run`` is the main job: a whole speed profile, fast-forwarded, recorded,
read back and summarised (`rotor_rig.cli.rig.run`). ``up`` and ``run`` take a start fault schedule
(``--faults``). This module holds their parsers; `rotor_rig.cli.rig.options` their defaults and input
checks, `rotor_rig.cli.rig.ros` what they share of ROS.

rclpy and ``nodes`` are imported inside the command functions only: ``rotor_rig`` stays the ROS-free library.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .._common import add_faults_option
from .cmd import send_rig_command
from .fault_cmd import send_fault_command
from .options import (
    DEFAULT_CMD_TIMEOUT_S,
    DEFAULT_RUN_RTF,
    DEFAULT_START_RPM,
    DEFAULT_UP_RTF,
    DEFAULT_VIEW_PORT,
)
from .run import run_rig_job
from .up import bring_up_rig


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
    add_faults_option(p)
    p.add_argument("--node", action="append", default=[], metavar="COMMAND", dest="nodes",
                   help="also start this command (a detector node, say) in the rig's ROS domain, stopped "
                        "with the rig, its output in DIR/logs/ (repeatable); score the events it publishes "
                        "with 'rotor-rig score DIR --from-bag'")
    p.add_argument("--events-topic", action="append", default=[], metavar="T", dest="events_topics",
                   help="also record the ConditionEvent messages on topic T (a detector node's own topic; "
                        "/rig/diagnostics/events is always recorded; repeatable)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run_rig_job)

    p = sub.add_parser("up", parents=[common, ros], help="run the ROS rig until Ctrl-C or a node dies")
    p.add_argument("--rtf", type=float, default=DEFAULT_UP_RTF, metavar="X",
                   help=f"real-time factor, 0 = as fast as possible (default {DEFAULT_UP_RTF:g})")
    p.add_argument("--start-rpm", type=float, default=DEFAULT_START_RPM, metavar="R",
                   help=f"initial speed when no --profile is given (rpm, default {DEFAULT_START_RPM:g})")
    p.add_argument("--profile", default=None, metavar="FILE|TEXT", help="initial speed profile")
    add_faults_option(p)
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
    p.set_defaults(func=bring_up_rig)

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
        c.set_defaults(func=send_rig_command)
    c = add("fault", "change a run-time fault key live (/rig/fault_command), e.g. disk2.eccentricity=1e-3")
    c.add_argument("assignment", metavar="KEY=VALUE",
                   help="a run-time fault key and its new value, e.g. rub.clearance=0.3e-3")
    c.add_argument("--ramp", type=float, default=0.0, metavar="S",
                   help="ramp to VALUE over S seconds of simulation time (default 0: a step)")
    c.add_argument("--at", type=float, default=0.0, metavar="T",
                   help="simulation time to act from (s; default 0: as soon as possible, the simulator's "
                        "present time plus its fault_lead_s, 0.25 s)")
    c.set_defaults(func=send_fault_command)
