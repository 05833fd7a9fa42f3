"""Write a diagnostics scenario (`rotor_rig.scenarios`) as a rig bag, offline.

The scenario is simulated with the simulator node's own runner (`rotor_rig.rig.RigRunner`, 10-ms chunks, the
outputs of `rotor_rig.rig.chunk_outputs`), its messages are built by `nodes.convert` (so their bytes equal the
rig's), serialised with rclpy and written with
`rotor_rig.bag.BagWriter` into ``OUT/<name>/bag/`` on the rig's topics with their QoS (`nodes.topics`):
/clock, /rig/probes, /rig/keyphasor, /rig/speed, /rig/ground_truth and one /rig/speed_trajectory at t = 0 (the
profile's knots). The log time of each message is its stamp, the simulation time it stands for, as the
recorder logs the live rig (`rotor_rig.bag.rig.head_stamp_ns`), and the bag carries the scenario's machine
(configuration and probe setup, `rotor_rig.bag.rig.machine_record`) as a recorded one does. The file
depends on the scenario alone, byte for byte: each message's CDR padding is zeroed
(`rotor_rig.bag.cdr.CdrPadding`; rclpy leaves whatever its buffer held there) and the bag is committed
every simulated second, never on the wall clock.
``OUT/<name>/scenario.json`` holds the definition and the measured truth.

Run: ``python -m nodes.scenario_writer OUT [NAME ...]`` (or ``rotor-rig scenarios``).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

from rclpy.serialization import serialize_message

from nodes import convert, topics
from rotor_rig.bag import BagWriter
from rotor_rig.bag.cdr import CdrPadding
from rotor_rig.bag.rig import CONFIG_RECORD, head_stamp_ns, machine_record
from rotor_rig.bag.types import message_definition
from rotor_rig.scenarios import SCENARIOS, Scenario, TruthRecorder, by_name, run_scenario

__all__ = ["write_scenario", "main"]

COMMIT_CHUNKS = 100  # a commit per simulated second (10-ms chunks): what a crash can lose, and the memory
NO_TIMED_COMMITS_S = 1e9
WRITTEN = (topics.CLOCK, topics.PROBES, topics.KEYPHASOR, topics.SPEED, topics.SPEED_TRAJECTORY,
           topics.GROUND_TRUTH)


def write_scenario(sc: Scenario, out_dir: str | Path) -> dict[str, Any]:
    """Simulate ``sc`` and write ``out_dir/bag/`` and ``out_dir/scenario.json``; returns the JSON's dict."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cfg = sc.config()
    truth = TruthRecorder(sc)
    w0 = time.perf_counter()
    counts = dict.fromkeys((t.name for t in WRITTEN), 0)
    prof = sc.speed_profile()
    machine = scenario_machine(sc, cfg)
    # Commits follow the simulation, not the wall clock (every COMMIT_CHUNKS chunks, and no timed ones), so
    # the same scenario is the same file, chunk for chunk, however fast the process that wrote it.
    with BagWriter(out / "bag", metadata={CONFIG_RECORD: machine}, flush_interval_s=NO_TIMED_COMMITS_S,
                   custom_data={f"{CONFIG_RECORD}.{k}": v for k, v in machine.items()}) as bag:
        ch = {t.name: bag.add_topic(t.name, t.type_name, t.bag_qos(), commit=False) for t in WRITTEN}
        bag.flush()  # one commit lists them all
        padding = {t.name: _padding(t.type_name) for t in WRITTEN}

        def put(topic: topics.Topic, msg: Any) -> None:
            # The log time is the message's own stamp, as the recorder logs the live rig. Zeroed padding:
            # the same scenario is the same bytes, whichever process wrote it.
            data = padding[topic.name](serialize_message(msg))
            bag.write(ch[topic.name], head_stamp_ns(data), data)
            counts[topic.name] += 1

        put(topics.SPEED_TRAJECTORY, convert.speed_trajectory_to_msg(sc.trajectory()))
        put(topics.CLOCK, convert.clock_to_msg(0.0))
        for k, outputs in enumerate(run_scenario(sc, truth), 1):
            for topic, msg in convert.rig_outputs_to_msgs(outputs):
                put(topic, msg)
            if k % COMMIT_CHUNKS == 0:
                bag.flush()
    wall = time.perf_counter() - w0
    doc = {"scenario": sc.to_dict(), "truth": truth.truth(), "messages": counts, "generation_wall_s": wall,
           "rtf": prof.duration_s / wall if wall > 0 else None}
    (out / "scenario.json").write_text(json.dumps(doc, indent=2, default=float))
    return doc


def _padding(type_name: str) -> CdrPadding:
    definition = message_definition(type_name)
    return CdrPadding(definition.msgtype, definition.text)


def scenario_machine(sc: Scenario, cfg: Any) -> dict[str, str]:
    """The machine record of a scenario: its overrides as ``--set`` strings, its probe setup, its fault
    schedule."""
    setup = sc.probe_setup(cfg)
    overrides = [f"{k}={json.dumps(v)}" for k, v in sc.overrides]
    return machine_record(cfg, overrides=overrides, probe_setup={
        "probes": [f"{p.name}:{p.node}:{p.angle_deg:g}" for p in setup.probes], "noise_m": setup.noise_m,
        "runout_m": list(sc.runout_m), "runout_phase_deg": list(sc.runout_phase_deg),
        "gap_voltage": setup.gap_voltage, "seed": setup.seed}, faults=sc.fault_schedule().text())


def write_suite(out_root: str | Path, names: list[str] | None = None, *, include_long: bool = True,
                log: Any = None) -> list[dict[str, Any]]:
    """Write the named scenarios (default: all; the long run only with ``include_long``) under
    ``out_root/<name>/``."""
    chosen = [by_name(n) for n in names] if names else [s for s in SCENARIOS if include_long or not s.long]
    docs = []
    for sc in chosen:
        doc = write_scenario(sc, Path(out_root) / sc.name)
        docs.append(doc)
        if log is not None:
            tr = doc["truth"]
            log(f"{sc.name}: {doc['scenario']['duration_s']:g} s simulated in "
                f"{doc['generation_wall_s']:.1f} s; "
                f"truth {', '.join(tr['conditions']) or 'clean'}"
                + ("" if all(tr["expect_met"].values()) and not tr["unexpected"] else
                   f"  (CHECK: expected {tr['expect_met']}, unexpected {tr['unexpected']})"))
    return docs


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        print("usage: python -m nodes.scenario_writer OUT [NAME ...]", file=sys.stderr)
        return 2
    write_suite(argv[0], argv[1:] or None, log=print)
    return 0


if __name__ == "__main__":
    sys.exit(main())
