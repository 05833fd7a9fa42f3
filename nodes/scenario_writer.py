"""Write a diagnostics scenario (`rotor_rig.scenarios`) as a rig bag, offline.

The scenario is simulated with the library as the simulator node runs it (10-ms chunks, `ProbeSetup.block`,
keyphasor instants, ground truth from ``sim.contact`` and the eccentricity ratios), its messages are built by
`nodes.convert` (so their bytes equal the rig's), serialised with rclpy and written with
`rotor_rig.bag.BagWriter` into ``OUT/<name>/bag/`` on the rig's topics with their QoS (`nodes.topics`):
/clock, /rig/probes, /rig/keyphasor, /rig/speed, /rig/ground_truth and one /rig/speed_trajectory at t = 0 (the
profile's knots). The log time of each message is its stamp, the simulation time it stands for, as the
recorder logs the live rig (`rotor_rig.bag.rig.head_stamp_ns`), and the bag carries the scenario's machine
(configuration and probe setup, `rotor_rig.bag.rig.machine_record`) as a recorded one does.
``OUT/<name>/scenario.json`` holds the definition and the measured truth.

Run: ``python -m nodes.scenario_writer OUT [NAME ...]`` (or ``rotor-rig scenarios``).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from rclpy.serialization import serialize_message

from nodes import convert, topics
from rotor_rig.bag import BagWriter
from rotor_rig.bag.rig import CONFIG_RECORD, head_stamp_ns, machine_record
from rotor_rig.scenarios import SCENARIOS, Scenario, TruthRecorder, by_name, run_scenario
from rotor_rig.speed import RPM
from rotor_rig.speed_command import CommanderStatus

__all__ = ["write_scenario", "main"]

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
    mode = "hold" if len(prof.knots_t) <= 2 and np.ptp(prof.knots_omega) == 0 else "profile"
    machine = scenario_machine(sc, cfg)
    with BagWriter(out / "bag", metadata={CONFIG_RECORD: machine},
                   custom_data={f"{CONFIG_RECORD}.{k}": v for k, v in machine.items()}) as bag:
        ch = {t.name: bag.add_topic(t.name, t.type_name, t.bag_qos()) for t in WRITTEN}

        def put(topic: topics.Topic, t_s: float, msg: Any) -> None:
            del t_s  # when the node publishes it; the log time is the message's own stamp, as recorded live
            data = serialize_message(msg)
            bag.write(ch[topic.name], head_stamp_ns(data), data)
            counts[topic.name] += 1

        traj = convert.speed_trajectory_msg(0.0, 1, 0, "profile", mode, prof.duration_s,
                                            [float(t) for t in prof.knots_t],
                                            [float(w / RPM) for w in prof.knots_omega])
        put(topics.SPEED_TRAJECTORY, 0.0, traj)
        put(topics.CLOCK, 0.0, convert.clock_msg(0.0))
        for c in run_scenario(sc, truth):
            t_pub = c.sim_t_s
            put(topics.PROBES, t_pub, convert.probe_block_msg(c.block))
            for t in c.keyphasor_s:
                put(topics.KEYPHASOR, t_pub, convert.keyphasor_msg(float(t)))
            m = mode if c.t_last_s < prof.duration_s else "idle"
            status = CommanderStatus(c.t_last_s, c.setpoint_rpm, m, "profile", 0)
            speed = convert.speed_state_msg(c.t_last_s, c.speed_rad_s, c.accel_rad_s2, c.phase_rad, status)
            speed.trajectory_sequence = 1
            speed.trajectory_applied_s = 0.0
            put(topics.SPEED, t_pub, speed)
            put(topics.GROUND_TRUTH, t_pub, convert.ground_truth_msg(
                c.t_last_s, cfg.rub.node, c.rub, tuple(cfg.bearing.nodes), c.ecc, c.bearing_xy))
            put(topics.CLOCK, t_pub, convert.clock_msg(c.sim_t_s))
    wall = time.perf_counter() - w0
    doc = {"scenario": sc.to_dict(), "truth": truth.truth(), "messages": counts, "generation_wall_s": wall,
           "rtf": prof.duration_s / wall if wall > 0 else None}
    (out / "scenario.json").write_text(json.dumps(doc, indent=2, default=float))
    return doc


def scenario_machine(sc: Scenario, cfg: Any) -> dict[str, str]:
    """The machine record of a scenario: its overrides as ``--set`` strings, its probe setup."""
    setup = sc.probe_setup(cfg)
    overrides = [f"{k}={json.dumps(v)}" for k, v in sc.overrides]
    return machine_record(cfg, overrides=overrides, probe_setup={
        "probes": [f"{p.name}:{p.node}:{p.angle_deg:g}" for p in setup.probes], "noise_m": setup.noise_m,
        "runout_m": list(sc.runout_m), "runout_phase_deg": list(sc.runout_phase_deg),
        "gap_voltage": setup.gap_voltage, "seed": setup.seed})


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
