"""``rotor-rig diagnose BAG``: the condition monitor over a recorded rig bag, offline.

It reads the bag's /rig/probes, /rig/keyphasor and /rig/speed (never /rig/ground_truth) and runs
`rotor_rig.diagnostics.Monitor` over them in the order the live diagnostics node receives them
(`rotor_rig.recording.diagnose_recording`), so it finds the events the live node published. The configuration
sets the monitor's levels and stator gap, as for the node: the one recorded in the bag
(`rotor_rig.bag.rig.bag_config`), with ``--config`` / ``--set`` on top; a bag without one (old or foreign)
uses the preset, after one warning line.

BAG is a run directory (holding ``bag/``), a bag directory or an ``.mcap`` file.

``--json`` prints ``{"events": [{"condition", "onset_s", "clear_s", "order", "probe", "revolution",
"value", "detail"}, ...], "summary": {...}}``, the fields of ``ConditionEvent`` (``clear_s`` null while
active, ``order`` and ``value`` null where there is none: ``value`` is the key figure, e.g. the critical
speed of a resonance in rpm); without it, a table. A missing, unreadable or foreign bag (no rig messages)
exits 1 with one line.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from ..config import RigConfig


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Register the ``diagnose`` sub-command."""
    p = sub.add_parser("diagnose", parents=[common],
                       help="condition monitoring (rub, subharmonics, oil whirl, ...) of a recorded bag")
    p.add_argument("bag", type=Path, metavar="BAG",
                   help="the recording: a run directory (holding bag/), a bag directory or an .mcap file")
    p.add_argument("--json", action="store_true", help='print {"events": [...], "summary": {...}}')
    p.set_defaults(func=diagnose_bag)


def report(rec: Any, monitor: Any, revolutions: int) -> dict[str, Any]:
    """The JSON report of a diagnosed `RigRecording`."""
    from ..diagnostics import CONDITIONS
    from ..diagnostics.event_io import event_to_json, json_number

    events = monitor.events
    counts = {c: sum(e.condition == c for e in events) for c in CONDITIONS}
    speeds = rec.speed_rpm
    summary = {
        "bag": str(rec.bag_dir),
        "revolutions_analysed": int(revolutions),
        "conditions": counts,
        "sensor_faults": [{"probe": e.probe, "onset_s": e.onset_s, "clear_s": json_number(e.clear_s),
                           "detail": e.detail} for e in events if e.condition == "sensor_fault"],
        "active_at_end": sum(e.active for e in events),
        "speed_min_rpm": float(speeds.min()) if len(speeds) else None,
        "speed_max_rpm": float(speeds.max()) if len(speeds) else None,
        "duration_s": rec.duration_s,
        "probe_blocks": len(rec.blocks),
        "keyphasor_pulses": len(rec.keyphasor_s),
        "recorded_events": len(rec.events),  # what a live diagnostics node published into the bag
    }
    return {"events": [event_to_json(e) for e in events], "summary": summary}


def table_lines(rep: dict[str, Any], monitor: Any) -> list[str]:
    """The readable form of `report`: a summary, then one row per event."""
    s = rep["summary"]

    def rng(a: float | None, b: float | None) -> str:
        return "–" if a is None else f"{a:.0f}–{b:.0f} rpm"

    lines = [f"bag: {s['bag']}",
             f"duration: {s['duration_s']:.3f} s, {s['probe_blocks']} probe blocks, "
             f"{s['keyphasor_pulses']} keyphasor pulses, speed {rng(s['speed_min_rpm'], s['speed_max_rpm'])}",
             f"revolutions analysed: {s['revolutions_analysed']}",
             "events: " + (", ".join(f"{c} {n}" for c, n in s["conditions"].items() if n) or "none")]
    events = monitor.events
    if events:
        lines.append("")
        lines.append(f"{'condition':<13} {'where':<10} {'onset s':>10} {'clear s':>10} {'order':>7}  detail")
        for e in events:
            clear = "active" if e.clear_s is None else f"{e.clear_s:.4f}"
            order = "" if e.order is None else f"{e.order:.4f}"
            lines.append(f"{e.condition:<13} {e.probe:<10} {e.onset_s:>10.4f} {clear:>10} {order:>7}  "
                         f"{e.detail}")
    return lines


def diagnose_bag(args: argparse.Namespace, cfg: RigConfig) -> int:
    """Read the bag, diagnose it, print the report."""
    from ..bag.rig import bag_config
    from ..recording import diagnose_recording, read_recording

    rec = read_recording(args.bag)
    cfg = bag_config(rec.bag_dir, args.config, args.overrides,
                     warn=lambda text: print(f"rotor-rig diagnose: warning: {text}", file=sys.stderr))
    revolutions = 0

    def count(features: list) -> None:
        nonlocal revolutions
        revolutions += len(features)

    monitor = diagnose_recording(rec, cfg, on_features=count)
    rep = report(rec, monitor, revolutions)
    if args.json:
        print(json.dumps(rep, indent=2))
    else:
        print("\n".join(table_lines(rep, monitor)))
    return 0
