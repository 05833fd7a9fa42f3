"""Diagnostics scenarios end to end: written as rig bags, read back with rosbags (a reader independent of
ours), diagnosed offline and scored against the ground truth; the requirements hold on them."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from nodes.scenario_writer import write_scenario
from rotor_rig.probes import ProbeBlock
from rotor_rig.recording import RigRecording, diagnose_recording, read_recording
from rotor_rig.scenarios import by_name
from rotor_rig.scoring import raise_delays, score_run

# Shortened members of the suite (the same definitions, less simulated time), and the whirl case as it is;
# four of the fault scenarios, their faults at 4 s, cut at 6 s.
CASES = {
    "clean_4500": replace(by_name("clean_4500"), profile="hold:4500:5"),
    "rub_light_4500": replace(by_name("rub_light_4500"), profile="hold:4500:5"),
    "whirl_6500": by_name("whirl_6500"),
    "missing_keyphasor_4500": replace(by_name("missing_keyphasor_4500"), profile="hold:4500:5"),
    **{n: replace(by_name(n), profile=by_name(n).profile.replace(":8", ":6")) for n in (
        "unbalance_small_3000", "preload_light_3000", "crack_growth_heavy_2000", "rub_offset_light_2000")},
}
FAULTS = {"unbalance_small_3000": "unbalance_change", "preload_light_3000": "preload",
          "crack_growth_heavy_2000": "crack", "rub_offset_light_2000": "rub"}


def read_with_rosbags(bag: Path) -> RigRecording:
    rec = RigRecording(bag_dir=bag)
    kp, speed, truth = [], [], []
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, _, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/rig/probes":
                n = int(msg.samples_per_channel)
                data = np.asarray(msg.data, dtype=float).reshape(len(msg.channel_names), n).copy()
                data.flags.writeable = False
                t0 = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
                rec.blocks.append(ProbeBlock(t0, float(msg.sample_rate_hz), tuple(msg.channel_names),
                                             tuple(float(a) for a in msg.mounting_angles_deg),
                                             tuple(int(x) for x in msg.nodes), msg.units, data,
                                             int(msg.first_sample_index)))
            elif conn.topic == "/rig/keyphasor":
                kp.append(msg.time_ref.sec + 1e-9 * msg.time_ref.nanosec)
            elif conn.topic == "/rig/speed":
                speed.append((msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec, msg.speed_rpm))
            elif conn.topic == "/rig/ground_truth":
                truth.append((msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec, msg.rub[0].in_contact))
    rec.keyphasor_s = np.asarray(kp)
    rec.speed_t_s, rec.speed_rpm = (np.asarray(v) for v in zip(*speed, strict=True))
    rec.truth_t_s = np.asarray([t for t, _ in truth])
    rec.truth_in_contact = np.asarray([c for _, c in truth], dtype=bool)
    return rec


@pytest.fixture(scope="module")
def scored(tmp_path_factory) -> dict[str, dict]:
    root = tmp_path_factory.mktemp("scenarios")
    out = {}
    for name, sc in CASES.items():
        doc = write_scenario(sc, root / name)
        bag = root / name / "bag"
        rec = read_with_rosbags(bag)
        cfg = sc.config()
        mon = diagnose_recording(rec, cfg)
        tr = doc["truth"]
        scores = score_run(events=mon.events, truth_t_s=rec.truth_t_s, truth_in_contact=rec.truth_in_contact,
                           speed_t_s=rec.speed_t_s, speed_rpm=rec.speed_rpm,
                           line_episodes=tr["line_episodes"], sensor_episodes=tr["sensor_episodes"],
                           fault_episodes=tr["fault_episodes"], t_from_s=sc.score_from_s,
                           raise_delay_revs=raise_delays(mon.config))
        out[name] = {"doc": doc, "rec": rec, "bag": bag, "scores": scores,
                     "json": root / name / "scenario.json"}
    return out


def test_truth_is_what_the_scenario_expects(scored):
    for name, r in scored.items():
        tr = r["doc"]["truth"]
        assert all(tr["expect_met"].values()), (name, tr["expect_met"])
        assert not tr["unexpected"], (name, tr["unexpected"])
        assert json.loads(r["json"].read_text())["scenario"]["name"] == CASES[name].name
    assert scored["rub_light_4500"]["doc"]["truth"]["contact_fraction_per_rev"]["mean"] < 0.5  # partial
    assert len(scored["missing_keyphasor_4500"]["doc"]["truth"]["sensor_episodes"]) == 1


def test_rosbags_reads_what_our_reader_reads(scored):
    r = scored["missing_keyphasor_4500"]
    ours = read_recording(r["bag"])
    theirs = r["rec"]
    assert len(ours.blocks) == len(theirs.blocks) == 500
    assert all(a.first_sample_index == b.first_sample_index and np.array_equal(a.data, b.data)
               for a, b in zip(ours.blocks, theirs.blocks, strict=True))
    np.testing.assert_allclose(ours.keyphasor_s, theirs.keyphasor_s, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(ours.truth_in_contact, theirs.truth_in_contact)
    n_rev = int(5 * 4500 / 60)
    assert len(theirs.keyphasor_s) in (n_rev - 2, n_rev - 1)  # one pulse dropped


def test_rub_requirements(scored):
    rub = [r["scores"]["rub"] for n, r in scored.items() if n not in FAULTS]
    episodes = sum(s.episodes for s in rub)
    assert episodes == 1
    assert sum(s.detected for s in rub) == episodes  # recall 1
    assert sum(s.alarms_false for s in rub) == 0  # precision 1: no false rub alarm in clean, whirl, keyphasor
    assert max(lat for s in rub for lat in s.latencies_revs) <= 10


def test_whirl_line_within_0_01_order(scored):
    s = scored["whirl_6500"]["scores"]["oil_whirl"]
    assert (s.detected, s.episodes, s.alarms_false) == (1, 1, 0)
    assert s.order_errors and max(s.order_errors) <= 0.01


def test_missing_keyphasor_detected_and_clean_run_quiet(scored):
    s = scored["missing_keyphasor_4500"]["scores"]["sensor_fault"]
    assert (s.detected, s.episodes, s.alarms_false) == (1, 1, 0)
    for name in ("clean_4500", "missing_keyphasor_4500"):
        for c, sc in scored[name]["scores"].items():
            assert sc.alarms_false == 0, (name, c)


def test_each_fault_is_labelled_from_the_simulation_and_found_alone(scored):
    """The truth of each fault scenario is its one fault (from the schedule the simulation applied, or rub
    contact), the monitor finds it within 10 revolutions, and raises no other scored condition."""
    for name, cond in FAULTS.items():
        tr = scored[name]["doc"]["truth"]
        assert tr["conditions"] == [cond], (name, tr["conditions"])
        assert tr["faults_in_force"] == CASES[name].fault_schedule().text()
        for c, s in scored[name]["scores"].items():
            assert s.alarms_false == 0, (name, c)
            if c == cond:
                assert (s.detected, s.episodes) == (1, 1), name
                assert s.latencies_revs and max(s.latencies_revs) <= 10.5, (name, s.latencies_revs)
    step = [e for e in scored["unbalance_small_3000"]["doc"]["truth"]["fault_episodes"]]
    assert [(e["condition"], e["onset_s"], e["end_s"]) for e in step] == [("unbalance_change", 4.0, 4.0)]
