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


# -- any detector's events (rotor-rig score --events) ------------------------------------------------------
def _truth_events(r: dict, shift_revs: float = 0.0) -> list[dict]:
    """One event per true episode of a scored run, in the diagnose --json schema, ``shift_revs`` late."""
    from rotor_rig.scoring import truth_episodes

    rec, tr = r["rec"], r["doc"]["truth"]

    def rpm_fn(t):
        return np.interp(t, rec.speed_t_s, rec.speed_rpm)

    out = []
    for ep in truth_episodes(truth_t_s=rec.truth_t_s, truth_in_contact=rec.truth_in_contact, rpm_fn=rpm_fn,
                             line_episodes=tr["line_episodes"], sensor_episodes=tr["sensor_episodes"],
                             fault_episodes=tr["fault_episodes"]):
        dt = shift_revs * 60.0 / float(rpm_fn(ep.start_s))
        out.append({"condition": ep.condition, "onset_s": ep.start_s + dt, "clear_s": ep.end_s + dt,
                    "probe": "keyphasor" if ep.condition == "sensor_fault" else "disk2", "order": ep.order})
    return out


def _score_events(scored, events: dict) -> dict:
    from rotor_rig.diagnostics.event_io import event_from_json
    from rotor_rig.scoring import score_dir

    root = next(iter(scored.values()))["bag"].parent.parent
    theirs = {run: [event_from_json(d, f"{run} {i}") for i, d in enumerate(evs)]
              for run, evs in events.items()}
    return score_dir(root, events=theirs)


def test_external_events_equal_to_the_truth_score_recall_and_precision_1(scored):
    res = _score_events(scored, {CASES[n].name: _truth_events(r) for n, r in scored.items()})
    conditions = [c for c, s in res["total"].items() if s.episodes]
    assert {"rub", "sensor_fault", "unbalance_change", "preload", "crack", "oil_whirl"} <= set(conditions)
    for c in conditions:
        t = res["total"][c]
        assert (t.recall, t.precision, t.alarms_false) == (1.0, 1.0, 0), (c, t)
        assert all(abs(lat) < 1e-9 for lat in t.latencies_revs), (c, t.latencies_revs)


def test_no_external_events_score_recall_0_and_shifted_onsets_add_latency(scored):
    res = _score_events(scored, {CASES[n].name: [] for n in scored})
    for c, t in res["total"].items():
        assert t.detected == 0 and t.alarms_true == t.alarms_false == 0, c
        assert t.recall in (None, 0.0), (c, t.recall)
    assert res["total"]["rub"].recall == 0.0
    r = scored["rub_light_4500"]
    late = _score_events(scored, {CASES["rub_light_4500"].name: _truth_events(r, shift_revs=3.0)})
    rub = next(x for x in late["runs"] if x["scenario"] == CASES["rub_light_4500"].name)["scores"]["rub"]
    assert (rub.detected, rub.alarms_false) == (rub.episodes, 0) and rub.episodes >= 1
    np.testing.assert_allclose(rub.latencies_revs, 3.0, atol=1e-6)


def test_score_events_cli_reads_json_and_json_lines_and_refuses_bad_entries(scored, tmp_path):
    import subprocess
    import sys

    root = next(iter(scored.values()))["bag"].parent.parent
    name = CASES["rub_light_4500"].name
    events = _truth_events(scored["rub_light_4500"])
    doc = tmp_path / "events.json"
    doc.write_text(json.dumps({name: events}))
    lines = tmp_path / "events.jsonl"
    lines.write_text("".join(json.dumps({"run": name, **e}) + "\n" for e in events))

    def score(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "rotor_rig", "score", *args], capture_output=True,
                              text=True, timeout=300, cwd=Path(__file__).resolve().parents[2])

    a = score(str(root), "--events", str(doc), "--json")
    b = score(str(root), "--events", str(lines), "--json")
    assert a.returncode == b.returncode == 0, (a.stderr, b.stderr)
    assert "no events given for" in a.stderr  # the other runs: scored as a detector that raised none
    ja, jb = json.loads(a.stdout), json.loads(b.stdout)
    assert ja["total"] == jb["total"]
    run = next(x for x in ja["runs"] if x["scenario"] == name)
    assert run["scores"]["rub"]["detected"] == run["scores"]["rub"]["episodes"] >= 1
    bad = {"unknown run": json.dumps({"no_such_run": events}),
           "unknown condition": json.dumps({name: [{**events[0], "condition": "wobble"}]}),
           "no onset": json.dumps({name: [{k: v for k, v in events[0].items() if k != "onset_s"}]}),
           "not JSON": "{" + json.dumps({"run": name, **events[0]}),
           "no run field": json.dumps(events[0]) + "\n" + json.dumps(events[0])}
    for what, text in bad.items():
        f = tmp_path / "bad.json"
        f.write_text(text)
        out = score(str(root), "--events", str(f))
        assert out.returncode == 2 and out.stdout == "", (what, out.stdout[-300:])
        assert out.stderr.count("\n") == 1 and "--events" in out.stderr, (what, out.stderr)


# -- offline detectors: the recording as arrays (rotor_rig.recording.open) and score_detector -------------
def test_open_gives_the_bags_samples_as_arrays_and_the_truth_only_when_asked(scored):
    from rotor_rig import recording
    from rotor_rig.probes import reading_m

    r = scored["crack_growth_heavy_2000"]
    sig = recording.open(r["bag"])
    ours = read_recording(r["bag"])
    blocks = ours.blocks
    k0 = blocks[0].first_sample_index
    assert sig.truth is None and sig.data_m.flags.c_contiguous and sig.data_m.dtype == np.float64
    assert sig.names == blocks[0].names and sig.fs_hz == blocks[0].fs_hz
    np.testing.assert_array_equal(sig.data_m, np.concatenate([reading_m(b.data, b.units) for b in blocks], 1))
    np.testing.assert_allclose(sig.t_s, (k0 + np.arange(sig.data_m.shape[1])) / sig.fs_hz, rtol=0, atol=0)
    np.testing.assert_array_equal(sig.keyphasor_s, ours.keyphasor_s)
    np.testing.assert_array_equal(sig.speed_rpm, ours.speed_rpm)
    np.testing.assert_array_equal(sig.channel("disk2_y"), sig.data_m[sig.names.index("disk2_y")])
    assert "disk2" in sig.planes
    # Design data only: the crack (a build-time fault key) is not in it; the stator gap is.
    assert CASES["crack_growth_heavy_2000"].config().crack.element > 0
    assert sig.design.crack.element == 0 and sig.design.crack.stiffness_loss == 0.0
    assert sig.design.rub.clearance == CASES["crack_growth_heavy_2000"].config().rub.clearance
    told = recording.open(r["bag"], truth=True).truth
    np.testing.assert_array_equal(told.t_s, ours.truth_t_s)
    np.testing.assert_array_equal(told.in_contact, ours.truth_in_contact)
    assert told.fault_schedule.text() == ours.fault_schedule.text()
    assert told.labels == r["doc"]["truth"] and told.labels["conditions"] == ["crack"]
    part = recording.open(r["bag"], start_s=1.25, end_s=2.5)
    i = int(round(1.25 * sig.fs_hz)) - k0
    np.testing.assert_array_equal(part.data_m, sig.data_m[:, i:i + int(round(1.25 * sig.fs_hz))])
    assert part.t_s[0] == pytest.approx(1.25)
    assert np.all((part.keyphasor_s >= 1.25) & (part.keyphasor_s < 2.5))


def test_score_detector_runs_a_callable_on_every_run_without_the_truth(scored):
    import importlib.util

    from rotor_rig.scoring import score_detector

    root = next(iter(scored.values()))["bag"].parent.parent
    spec = importlib.util.spec_from_file_location("baseline_detector",
                                                  Path(__file__).resolve().parents[2] / "examples"
                                                  / "baseline_detector.py")
    baseline = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(baseline)
    seen = []

    def detector(sig):
        seen.append(sig.truth)
        return baseline.detect(sig)

    res = score_detector(root, detector)
    assert len(seen) == len(scored) and all(t is None for t in seen)
    assert len(res["runs"]) == len(scored)
    kp = res["total"]["sensor_fault"]
    assert (kp.detected, kp.episodes, kp.alarms_false) == (1, 1, 0)  # the dropped pulse, by interval
