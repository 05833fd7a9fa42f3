"""``rotor-rig scenarios`` (write the diagnostics scenario suite as rig bags) and ``rotor-rig score`` (run the
condition monitor offline on bags and score its events against the ground truth, `rotor_rig.scoring`).

``score`` takes a scenario directory (``scenario.json`` + ``bag/``), a run or bag directory, an ``.mcap``
file, or a folder of scenario directories. It scores our monitor's events, or with ``--events FILE`` any
detector's (`rotor_rig.diagnostics.event_io`), by the same rules. The configuration of each run is the one
recorded in its bag (`rotor_rig.bag.rig.bag_config`), else the overrides of its ``scenario.json`` (bags
written before the bag carried its machine), else the preset with a warning; ``--config`` / ``--set`` apply on
top. A ``scenario.json`` that does not parse, or a bag without rig messages, is one line naming the file (exit
2). The reading and scoring of the bags is `rotor_rig.scoring.score_dir`; this module prints it.

``scenarios`` takes no ``--config`` / ``--set``: each scenario defines its machine (the preset plus its own
overrides), and its bag records it.

ROS (rclpy, ``nodes``) is imported inside the command functions only.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from ..config import RigConfig
from ..errors import ConfigError
from ..scoring import SCORED, ConditionScore, score_dir


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Register ``scenarios`` and ``score``."""
    # The suite defines its own machine (the preset plus each scenario's overrides, recorded in its bag), so
    # scenarios takes no --config/--set: a changed machine would be another suite, scored against the same
    # requirements.
    p = sub.add_parser("scenarios", help="write the diagnostics scenarios as rig bags (DIR/<name>/bag, "
                                         "scenario.json)",
                       description="Write the diagnostics scenario suite as rig bags. Each scenario defines "
                                   "its machine (the nan2025 preset plus its own overrides, recorded in its "
                                   "bag), so there is no --config or --set.")
    p.add_argument("--out", type=Path, default=Path("recordings/scenarios"), metavar="DIR",
                   help="where the scenarios go (default recordings/scenarios)")
    p.add_argument("--only", nargs="+", default=None, metavar="NAME", help="only these scenarios")
    p.add_argument("--list", action="store_true", help="list the scenarios and exit")
    p.set_defaults(func=write_scenarios, config=None, overrides=[])
    p = sub.add_parser("score", parents=[common],
                       help="diagnose bags offline and score the events against the ground truth",
                       description="Diagnose bags offline and score the events against the ground truth. "
                                   "Each run is diagnosed with the configuration recorded in its bag (else "
                                   "its scenario.json's overrides, else the preset, after a warning); "
                                   "--config and --set apply on top, e.g. to score other monitor levels.")
    p.add_argument("path", type=Path, metavar="BAG|DIR",
                   help="a scenario directory (scenario.json + bag/), a bag directory, or a folder of "
                        "scenarios")
    p.add_argument("--json", action="store_true", help="print the scores as JSON")
    p.add_argument("--events", type=Path, default=None, metavar="FILE",
                   help="score these events (any detector's) instead of diagnosing the bags: a JSON object "
                        "keyed by run name, each a list of events in the 'diagnose --json' schema "
                        "(condition, onset_s, clear_s, probe, optional order, value), or JSON Lines with a "
                        "'run' field")
    p.add_argument("--from-bag", action="store_true",
                   help="score the ConditionEvents a node published and the bag recorded (a detector node "
                        "run with 'rotor-rig run --node'), instead of diagnosing the bags")
    p.add_argument("--events-topic", default=None, metavar="T",
                   help="with --from-bag: the topic of those events (default /rig/diagnostics/events)")
    p.set_defaults(func=score_bags)


def write_scenarios(args: argparse.Namespace, cfg: RigConfig) -> int:
    """Write the suite (or ``--only`` some of it) as rig bags, or ``--list`` it."""
    from ..output_paths import check_output_dir
    from ..scenarios import SCENARIOS, by_name

    if args.list:
        for s in SCENARIOS:
            print(f"{s.name:26s} {s.speed_profile().duration_s:6.0f} s  {s.description}")
        return 0
    for n in args.only or ():
        try:
            by_name(n)
        except KeyError as e:
            raise ConfigError("--only", n, str(e.args[0])) from None
    check_output_dir(args.out, "--out")
    from nodes.scenario_writer import write_suite

    w0 = time.perf_counter()
    docs = write_suite(args.out, args.only, log=lambda s: print(s, flush=True))
    print(f"{len(docs)} scenarios in {args.out} ({time.perf_counter() - w0:.1f} s)")
    return 0


def _f(v: float | None, fmt: str = ".2f") -> str:
    return "-" if v is None else format(v, fmt)


def _cell(s: ConditionScore) -> str:
    if not (s.episodes or s.alarms_true or s.alarms_false or s.alarms_optional):
        return ""
    txt = f"{s.detected}/{s.episodes}"
    if s.alarms_false:
        txt += f" FA{s.alarms_false}"
    if s.latencies_revs:
        txt += f" {_f(s.median_latency_revs, '.1f')}rev"
    if s.deadline_episodes:
        txt += f" in time {s.deadlines_met}/{s.deadline_episodes}"
    if s.order_errors:
        txt += f" Δo{max(s.order_errors):.3f}"
    return txt


def format_tables(res: dict[str, Any]) -> str:
    """The per-scenario and per-condition tables (markdown)."""
    lines = ["| scenario | truth | " + " | ".join(SCORED) + " |", "|---|---|" + "---|" * len(SCORED)]
    for r in res["runs"]:
        lines.append(f"| {r['scenario']} | {', '.join(r['truth']) or 'clean'} | "
                     + " | ".join(_cell(r["scores"][c]) for c in SCORED) + " |")
    lines += ["", "cells: episodes detected / required, FA = false alarms, median latency (revolutions), "
              "in time = found before the deadline (a crack on a run-up: the end of the run-up), "
              "Δo = largest order error", "",
              "| condition | episodes | detected | alarms true | false | precision | recall | median latency "
              "(rev) | in time | false alarms / h | max order error |", "|---" * 11 + "|"]
    for c in SCORED:
        s = res["total"][c]
        in_time = f"{s.deadlines_met}/{s.deadline_episodes}" if s.deadline_episodes else "-"
        lines.append(f"| {c} | {s.episodes} | {s.detected} | {s.alarms_true} | {s.alarms_false} | "
                     f"{_f(s.precision, '.3f')} | {_f(s.recall, '.3f')} | "
                     f"{_f(s.median_latency_revs, '.1f')} | {in_time} | "
                     f"{s.false_alarms_per_hour:.1f} | {_f(s.max_order_error, '.4f')} |")
    lines += ["", "| requirement | target | measured | met |", "|---|---|---|---|"]
    for k, v in res["requirements"].items():
        val = v["value"]
        shown = val if isinstance(val, int | str) else _f(val, '.4g')
        lines.append(f"| {k} | {v['target']} | {shown} | "
                     f"{'yes' if v['met'] else 'NO'} |")
    return "\n".join(lines)


def _jsonable(res: dict[str, Any]) -> dict[str, Any]:
    out = dict(res)
    out["runs"] = [{**r, "scores": {c: s.to_dict() for c, s in r["scores"].items()}} for r in res["runs"]]
    out["total"] = {c: s.to_dict() for c, s in res["total"].items()}
    return out


def score_bags(args: argparse.Namespace, cfg: RigConfig) -> int:
    """Score every run under ``args.path`` (`rotor_rig.scoring.score_dir`); print the tables or JSON."""
    log = None if args.json else (lambda s: print(s, file=sys.stderr, flush=True))
    if not args.path.exists():
        raise ConfigError("path", str(args.path), "an existing bag, run or scenario directory, or .mcap file")
    from ..recording import topics

    if args.events is not None and args.from_bag:
        raise ConfigError("--from-bag", True, "either --events FILE or --from-bag, not both")
    if args.events_topic is not None and not args.from_bag:
        raise ConfigError("--events-topic", args.events_topic, "used with --from-bag")
    events = None
    events_topic = (args.events_topic or topics.EVENTS) if args.from_bag else None
    if args.events is not None:
        from ..diagnostics.event_io import read_events_file

        events = read_events_file(args.events)
    res = score_dir(args.path, log=log, config_file=args.config, overrides=args.overrides, events=events,
                    events_topic=events_topic,
                    warn=lambda text: print(f"rotor-rig score: warning: {text}", file=sys.stderr))
    if args.json:
        print(json.dumps(_jsonable(res), indent=2, default=float))
    else:
        print(format_tables(res))
        print(f"\nscored {len(res['runs'])} runs in {res['wall_s']:.1f} s")
    return 0
