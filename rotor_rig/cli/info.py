"""``rotor-rig info BAG [--json]``: what a recording holds, as ``ros2 bag info`` tells it.

BAG is a run directory (holding ``bag/``), a bag directory or an ``.mcap`` file, of this rig or any other
rosbag2 writer. It prints the files and their size, the duration, the first and last log time, the message
count, each topic with its type, count, serialization format and offered QoS, the configuration recorded in
the bag (`rotor_rig.bag.rig.read_machine`: preset, ``--config`` file, ``--set`` overrides, probe setup; the
whole TOML with ``--json``) and whether the bag is complete.

Complete or cut: a file whose summary and footer read, and whose chunks all decompress to their size and
CRC, is complete; its figures come from the summary (no message is decoded; checking the chunks takes about
5 s per GB of bag on the 2-core development host). A file without a summary is read from its start up to
the damage: the figures are those of the readable part. Either way the status says where reading stops
(``cut short after byte N of M`` or ``corrupt at byte N of M (...)``); the command then exits 1, as
``play`` does for a cut bag, after printing everything it could read. ``rotor_rig.bag.recover_bag`` makes a
cut bag whole again. Exit 0: complete; 1: cut, damaged or unreadable; 2: bad input.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import sys
from pathlib import Path
from typing import Any

from ..config import RigConfig
from ._common import EXIT_ERROR, EXIT_OK

EXIT_DAMAGED = EXIT_ERROR  # a cut, damaged or unreadable bag
_EPOCH_FROM_NS = 10**18 // 2  # log times past ~2001 are wall-clock (foreign bags); below, simulation time


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Register the ``info`` sub-command."""
    p = sub.add_parser("info", parents=[common],
                       help="what a recording holds (as ros2 bag info): topics, counts, QoS, duration, "
                            "recorded configuration, complete or cut")
    p.add_argument("bag", type=Path, metavar="BAG",
                   help="the recording: a run directory (holding bag/), a bag directory or an .mcap file")
    p.add_argument("--json", action="store_true", help="print the information as JSON")
    p.set_defaults(func=print_bag_info)


def bag_info(path: str | Path) -> dict[str, Any]:
    """The information ``info`` prints, as a JSON-ready dict (see the module docstring).

    Raises
    ------
    BagError
        Nothing there, or no MCAP file.
    """
    from mcap.reader import make_reader

    from ..bag.reader import BagStream, bag_files, locate_damage, parse_qos, resolve_bag
    from ..bag.rig import read_machine

    where = resolve_bag(path)
    files = bag_files(where)
    topics: dict[str, dict[str, Any]] = {}
    start = end = None
    total = 0
    damage = None
    for file in files:
        summary = None
        try:
            with file.open("rb") as f:
                summary = make_reader(f).get_summary()
        except Exception:  # noqa: BLE001, S110 - no summary (cut short): read the file instead
            pass
        if summary is not None and summary.statistics is not None:
            st = summary.statistics
            for cid, ch in summary.channels.items():
                schema = summary.schemas.get(ch.schema_id)
                t = topics.setdefault(ch.topic, _topic(ch.topic, schema.name if schema else "",
                                                       ch.message_encoding,
                                                       parse_qos(ch.metadata.get("offered_qos_profiles", "")),
                                                       ch.metadata.get("topic_type_hash", "")))
                t["count"] += st.channel_message_counts.get(cid, 0)
            if st.message_count:
                start = st.message_start_time if start is None else min(start, st.message_start_time)
                end = st.message_end_time if end is None else max(end, st.message_end_time)
            total += st.message_count
            continue
        stream = BagStream(file)
        for m in stream:
            t = topics.setdefault(m.topic.name, _topic(m.topic.name, m.topic.type_name, m.topic.encoding,
                                                       m.topic.qos, ""))
            t["count"] += 1
            total += 1
            start = m.log_time_ns if start is None else min(start, m.log_time_ns)
            end = m.log_time_ns if end is None else max(end, m.log_time_ns)
        for name, bt in stream.topics_seen.items():
            topics.setdefault(name, _topic(name, bt.type_name, bt.encoding, bt.qos, ""))
        damage = stream.error or f"{file}: no summary (the writer did not finish it)"
    if damage is None:  # the summary says nothing of the data: check every chunk's size and CRC too
        damage = next((f"{file}: {why}" for file in files if (why := locate_damage(file))), None)
    machine = read_machine(where)
    return {
        "path": str(where),
        "files": [{"path": str(f), "size_bytes": f.stat().st_size} for f in files],
        "size_bytes": sum(f.stat().st_size for f in files),
        "complete": damage is None,
        "damage": damage,
        "message_count": total,
        "start_ns": start, "end_ns": end,
        "start_s": None if start is None else start / 1e9,
        "end_s": None if end is None else end / 1e9,
        "duration_s": 0.0 if start is None else (end - start) / 1e9,
        "topics": sorted(topics.values(), key=lambda t: t["name"]),
        "configuration": _machine_json(machine),
    }


def _topic(name: str, type_name: str, encoding: str, qos: Any, type_hash: str) -> dict[str, Any]:
    return {"name": name, "type": type_name, "count": 0, "serialization_format": encoding,
            "qos": [q.to_dict() for q in qos], "type_hash": type_hash}


def _machine_json(machine: dict[str, str] | None) -> dict[str, Any] | None:
    if machine is None:
        return None
    out: dict[str, Any] = dict(machine)
    for key in ("overrides", "probe_setup"):
        try:
            out[key] = json.loads(machine.get(key, "null"))
        except json.JSONDecodeError:
            pass  # shown as stored
    return out


def _time_text(ns: int | None) -> str:
    if ns is None:
        return "-"
    text = f"{ns // 1_000_000_000}.{ns % 1_000_000_000:09d} s"  # exact: a float of 1.7e9 s keeps ~0.2 us
    if ns >= _EPOCH_FROM_NS:
        when = _dt.datetime.fromtimestamp(ns * 1e-9, _dt.UTC).strftime("%Y-%m-%d %H:%M:%S.%f UTC")
        text += f" ({when})"
    return text


def _qos_text(qos: list[dict[str, Any]]) -> str:
    if not qos:
        return "-"
    return "; ".join(f"{q['reliability']}, {q['history']} {q['depth']}, {q['durability']}" for q in qos)


def info_lines(info: dict[str, Any]) -> list[str]:
    """The readable form of `bag_info`."""
    files = ", ".join(f"{Path(f['path']).name} ({f['size_bytes'] / 1e6:.1f} MB)" for f in info["files"])
    lines = [f"Bag:               {info['path']}",
             f"Files:             {files}",
             f"Bag size:          {info['size_bytes'] / 1e6:.1f} MB",
             f"Status:            {'complete' if info['complete'] else info['damage']}",
             f"Duration:          {info['duration_s']:.9f} s",
             f"Start:             {_time_text(info['start_ns'])}",
             f"End:               {_time_text(info['end_ns'])}",
             f"Messages:          {info['message_count']}",
             "Topic information:"]
    width = max((len(t["name"]) for t in info["topics"]), default=0)
    tw = max((len(t["type"]) for t in info["topics"]), default=0)
    for t in info["topics"]:
        lines.append(f"  {t['name']:<{width}}  {t['type']:<{tw}}  count {t['count']:<7}  "
                     f"{t['serialization_format']}  QoS {_qos_text(t['qos'])}")
    m = info["configuration"]
    if m is None:
        lines.append("Configuration:     none recorded (an old or a foreign bag; readers use the preset)")
    else:
        overrides = m.get("overrides") or []
        setup = m.get("probe_setup") or {}
        probes = setup.get("probes", []) if isinstance(setup, dict) else []
        lines += [f"Configuration:     preset {m.get('preset', '?')}, rotor_rig {m.get('version', '?')}",
                  f"  --config:        {m.get('config_file') or '-'}",
                  f"  --set:           {' '.join(overrides) if isinstance(overrides, list) else overrides}",
                  f"  probes:          {' '.join(probes) or 'the default (X/Y at both bearings and disks)'}"]
        if isinstance(setup, dict) and any(setup.get(k) for k in ("noise_m", "runout_m", "gap_voltage")):
            lines.append(f"  probe signal:    noise {setup.get('noise_m', 0):g} m, runout "
                         f"{setup.get('runout_m', [])} m, gap voltage {bool(setup.get('gap_voltage'))}, "
                         f"seed {setup.get('seed', 0)}")
        lines.append("  (the whole effective configuration: --json, configuration.config_toml)")
    return lines


def print_bag_info(args: argparse.Namespace, cfg: RigConfig) -> int:
    """Print what the recording holds; exit 1 when it is cut or damaged (module docstring)."""
    del cfg  # a bag describes itself
    info = bag_info(args.bag)
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        print("\n".join(info_lines(info)))
    if not info["complete"]:
        print(f"rotor-rig info: {info['damage']}", file=sys.stderr)
        return EXIT_DAMAGED
    return EXIT_OK
