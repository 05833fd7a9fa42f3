"""``rotor-rig scenarios`` (write the diagnostics scenario suite as rig bags) and ``rotor-rig score`` (run the
condition monitor offline on bags and score its events against the ground truth, `rotor_rig.scoring`).

``score`` takes a scenario directory (``scenario.json`` + ``bag/``), a run or bag directory, an ``.mcap``
file, or a folder of scenario directories. The configuration of each run is the one recorded in its bag
(`rotor_rig.bag.rig.bag_config`), else the overrides of its ``scenario.json`` (bags written before the bag
carried its machine), else the preset with a warning; ``--config`` / ``--set`` apply on top. A
``scenario.json`` that does not parse, or a bag without rig messages, is one line naming the file (exit 2).

ROS (rclpy, ``nodes``) is imported inside the command functions only.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from ..config import RigConfig, load_config
from ..errors import ConfigError, RotorRigError
from ..scoring import SCORED, ConditionScore, score_run, summarise

__all__ = ["add_parser", "score_dir", "score_one"]

REQUIREMENTS = {"rub_recall": 0.95, "rub_precision": 0.95, "rub_median_latency_revs": 10.0,
                "line_order_error": 0.01}
LONG_FA_RUN = "long_clean_noisy_5200"


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Register ``scenarios`` and ``score``."""
    p = sub.add_parser("scenarios", parents=[common],
                       help="write the diagnostics scenarios as rig bags (DIR/<name>/bag, scenario.json)")
    p.add_argument("--out", type=Path, default=Path("recordings/scenarios"), metavar="DIR",
                   help="where the scenarios go (default recordings/scenarios)")
    p.add_argument("--only", nargs="+", default=None, metavar="NAME", help="only these scenarios")
    p.add_argument("--list", action="store_true", help="list the scenarios and exit")
    p.set_defaults(func=cmd_scenarios)
    p = sub.add_parser("score", parents=[common],
                       help="diagnose bags offline and score the events against the ground truth")
    p.add_argument("path", type=Path, metavar="BAG|DIR",
                   help="a scenario directory (scenario.json + bag/), a bag directory, or a folder of "
                        "scenarios")
    p.add_argument("--json", action="store_true", help="print the scores as JSON")
    p.set_defaults(func=cmd_score)


def cmd_scenarios(args: argparse.Namespace, cfg: RigConfig) -> int:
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


def _is_bag_dir(path: Path) -> bool:
    return any(path.glob("*.mcap")) or (path / "metadata.yaml").exists()


def _find_runs(path: Path) -> list[tuple[Path, Path | None]]:
    """(bag, scenario.json or None) for a scenario or run dir (holding bag/), a bag dir, an .mcap file or a
    folder of scenario dirs."""
    def one(bag: Path, sj: Path) -> list[tuple[Path, Path | None]]:
        return [(bag, sj if sj.exists() else None)]

    if path.is_file():
        return one(path, path.parent.parent / "scenario.json")
    if _is_bag_dir(path):
        return one(path, path.parent / "scenario.json")
    if (path / "bag").is_dir():
        return one(path / "bag", path / "scenario.json")
    runs = []
    for d in sorted(p for p in path.iterdir() if p.is_dir()) if path.is_dir() else ():
        if _is_bag_dir(d) or (d / "bag").is_dir():
            runs += _find_runs(d)
    if not runs:
        raise ConfigError("path", str(path), "a bag directory, a scenario directory or a folder of them")
    return runs


def _scenario_doc(path: Path) -> dict[str, Any]:
    """scenario.json, checked for what scoring reads (ConfigError naming the file otherwise)."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        sc = doc["scenario"]
        _ = (doc["truth"], sc["name"], float(sc["score_from_s"]), dict(sc.get("overrides") or {}))
        return doc
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError, ValueError) as e:
        why = " ".join(str(e).split()) or type(e).__name__
        if isinstance(e, KeyError):
            why = f"no {e.args[0]!r}"
        raise ConfigError("path", str(path), f"a scenario.json as 'rotor-rig scenarios' writes it ({why})"
                          ) from None


def score_one(bag: Path, scenario_json: Path | None, *, config_file: Path | None = None,
              overrides: tuple[str, ...] | list[str] = (), warn: Any = None) -> dict[str, Any]:
    """Diagnose one bag offline and score it; the per-condition scores and what was diagnosed.

    The configuration: the bag's recorded one, else ``scenario.json``'s overrides, else the preset (after a
    ``warn`` line); ``config_file`` and ``overrides`` on top.
    """
    from ..bag.rig import bag_config, read_machine
    from ..recording import diagnose_recording, read_recording

    doc = _scenario_doc(scenario_json) if scenario_json is not None else None
    try:
        rec = read_recording(bag)
    except RotorRigError as e:
        if "no rig messages" in str(e):
            raise ConfigError("path", str(bag), f"a rig bag, not one with no rig messages ({e})") from None
        raise
    if read_machine(rec.bag_dir) is None and doc is not None:
        # A scenario bag written before bags carried their machine: its scenario.json has the overrides.
        cfg = load_config(config_file)
        sc_overrides = doc["scenario"].get("overrides") or {}
        cfg = load_config_over(cfg.with_overrides(sc_overrides) if sc_overrides else cfg, overrides)
    else:
        cfg = bag_config(rec.bag_dir, config_file, overrides, warn=warn)
    if doc is not None:
        truth = doc["truth"]
        name, t_from = doc["scenario"]["name"], float(doc["scenario"]["score_from_s"])
    else:
        truth, name, t_from = {}, bag.name, 0.0
    w0 = time.perf_counter()
    mon = diagnose_recording(rec, cfg)
    events = list(mon.events)
    if not len(rec.truth_t_s) and not len(rec.speed_t_s):
        raise ConfigError("path", str(bag), "a rig bag with /rig/ground_truth or /rig/speed messages")
    t_end = float(rec.truth_t_s[-1]) if len(rec.truth_t_s) else float(rec.speed_t_s[-1])
    scores = score_run(events=events, truth_t_s=rec.truth_t_s, truth_in_contact=rec.truth_in_contact,
                       speed_t_s=rec.speed_t_s, speed_rpm=rec.speed_rpm,
                       line_episodes=truth.get("line_episodes", ()),
                       sensor_episodes=truth.get("sensor_episodes", ()), t_from_s=t_from, t_end_s=t_end,
                       raise_delay_revs=_raise_delays(mon.config))
    wall = time.perf_counter() - w0
    return {"scenario": name, "bag": str(bag), "duration_s": t_end, "truth": truth.get("conditions", []),
            "description": doc["scenario"]["description"] if doc else "",
            "scores": scores, "wall_s": wall,
            "events": [{"condition": e.condition, "probe": e.probe, "onset_s": e.onset_s,
                        "clear_s": e.clear_s, "order": e.order, "detail": e.detail}
                       for e in events if e.condition in SCORED]}


def load_config_over(cfg: RigConfig, overrides: tuple[str, ...] | list[str]) -> RigConfig:
    """``cfg`` with ``--set`` strings applied in order."""
    from ..config import parse_override

    for text in overrides:
        cfg = cfg.with_overrides(dict([parse_override(text)]))
    return cfg


def _raise_delays(mc: Any) -> dict[str, float]:
    """Revolutions between an event's onset and the monitor raising it: the rub latch needs ``n_on``
    revolutions; a spectrum event's onset is the start of the last revolution of its window (one more)."""
    return {"rub": float(mc.rub.n_on), "oil_whirl": 1.0, "subharmonic": 1.0, "sensor_fault": 0.0}


def _requirements(total: dict[str, ConditionScore], runs: list[dict[str, Any]]) -> dict[str, Any]:
    rub = total["rub"]
    errs = total["oil_whirl"].order_errors + total["subharmonic"].order_errors
    long_runs = [r for r in runs if r["scenario"] == LONG_FA_RUN]
    out = {
        "rub_recall": {"value": rub.recall, "target": ">= 0.95",
                       "met": rub.recall is not None and rub.recall >= REQUIREMENTS["rub_recall"]},
        "rub_precision": {"value": rub.precision, "target": ">= 0.95",
                          "met": rub.precision is not None
                          and rub.precision >= REQUIREMENTS["rub_precision"]},
        "rub_median_latency_revs": {"value": rub.median_latency_revs, "target": "<= 10",
                                    "met": rub.median_latency_revs is not None
                                    and rub.median_latency_revs <= REQUIREMENTS["rub_median_latency_revs"]},
        "line_order_error": {"value": max(errs) if errs else None, "target": "<= 0.01 (every event)",
                             "met": bool(errs) and max(errs) <= REQUIREMENTS["line_order_error"]},
    }
    if long_runs:
        fa = long_runs[0]["scores"]["rub"].alarms_false
        out["long_run_false_rub_alarms"] = {"value": fa, "target": "0", "met": fa == 0}
    return out


def score_dir(path: Path, log: Any = None, *, config_file: Path | None = None,
              overrides: tuple[str, ...] | list[str] = (), warn: Any = None) -> dict[str, Any]:
    """Score every run under ``path``: per run, per condition, the suite totals and the requirements."""
    w0 = time.perf_counter()
    runs = []
    for bag, sj in _find_runs(path):
        r = score_one(bag, sj, config_file=config_file, overrides=overrides, warn=warn)
        runs.append(r)
        if log is not None:
            log(f"scored {r['scenario']} ({r['duration_s']:.0f} s of data in {r['wall_s']:.1f} s)")
    total = summarise([r["scores"] for r in runs])
    return {"runs": runs, "total": total, "requirements": _requirements(total, runs),
            "wall_s": time.perf_counter() - w0}


def _f(v: float | None, fmt: str = ".2f") -> str:
    return "-" if v is None else format(v, fmt)


def _cell(s: ConditionScore) -> str:
    if not (s.episodes or s.alarms_true or s.alarms_false or s.alarms_optional):
        return ""
    txt = f"{s.detected}/{s.episodes}"
    if s.alarms_false:
        txt += f" FA{s.alarms_false}"
    if s.condition == "rub" and s.latencies_revs:
        txt += f" {_f(s.median_latency_revs, '.1f')}rev"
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
              "Δo = largest order error", "",
              "| condition | episodes | detected | alarms true | false | precision | recall | median latency "
              "(rev) | false alarms / h | max order error |", "|---|---|---|---|---|---|---|---|---|---|"]
    for c in SCORED:
        s = res["total"][c]
        lines.append(f"| {c} | {s.episodes} | {s.detected} | {s.alarms_true} | {s.alarms_false} | "
                     f"{_f(s.precision, '.3f')} | {_f(s.recall, '.3f')} | "
                     f"{_f(s.median_latency_revs, '.1f')} | "
                     f"{s.false_alarms_per_hour:.1f} | {_f(s.max_order_error, '.4f')} |")
    lines += ["", "| requirement | target | measured | met |", "|---|---|---|---|"]
    for k, v in res["requirements"].items():
        val = v["value"]
        lines.append(f"| {k} | {v['target']} | {val if isinstance(val, int) else _f(val, '.4g')} | "
                     f"{'yes' if v['met'] else 'NO'} |")
    return "\n".join(lines)


def _jsonable(res: dict[str, Any]) -> dict[str, Any]:
    out = dict(res)
    out["runs"] = [{**r, "scores": {c: s.to_dict() for c, s in r["scores"].items()}} for r in res["runs"]]
    out["total"] = {c: s.to_dict() for c, s in res["total"].items()}
    return out


def cmd_score(args: argparse.Namespace, cfg: RigConfig) -> int:
    log = None if args.json else (lambda s: print(s, file=sys.stderr, flush=True))
    if not args.path.exists():
        raise ConfigError("path", str(args.path), "an existing bag, run or scenario directory, or .mcap file")
    res = score_dir(args.path, log=log, config_file=args.config, overrides=args.overrides,
                    warn=lambda text: print(f"rotor-rig score: warning: {text}", file=sys.stderr))
    if args.json:
        print(json.dumps(_jsonable(res), indent=2, default=float))
    else:
        print(format_tables(res))
        print(f"\nscored {len(res['runs'])} runs in {res['wall_s']:.1f} s")
    return 0
