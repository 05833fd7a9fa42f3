"""The commands that read a recording (diagnose, score, view, info): the three ways to name it, the design
data taken from the bag, and one clear line for every bad recording. They run in this process
(`rotor_rig.cli.main`), on a 1-s scenario bag written by the scenario writer: 5200 rpm with the stator gap
narrowed to 0.3 mm by an override, so the bag's own configuration decides whether there is a rub."""

from __future__ import annotations

import json
import shutil
import warnings
from pathlib import Path

import pytest

pytest.importorskip("rotor_rig_msgs")

from nodes.scenario_writer import write_scenario  # noqa: E402
from rotor_rig.bag import BagWriter  # noqa: E402
from rotor_rig.bag.reader import BagStream, bag_topics  # noqa: E402
from rotor_rig.cli import main  # noqa: E402
from rotor_rig.scenarios import Scenario  # noqa: E402

GAP = Scenario("gap_5200", "5200 rpm, stator gap 0.3 mm", "hold:5200:1",
               overrides=(("rub.clearance", 0.3e-3),), score_from_s=0.0)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("rec") / "gap_5200"
    write_scenario(GAP, out)
    return out


def _copy_without_machine(run: Path, out: Path) -> Path:
    """The same messages in a bag without the machine record: a bag written before bags carried it."""
    topics = bag_topics(run / "bag")
    with BagWriter(out / "bag") as w:
        ch = {n: w.add_topic(n, t.type_name, t.qos) for n, t in topics.items()}
        for m in BagStream(run / "bag"):
            w.write(ch[m.topic.name], m.log_time_ns, m.data, m.publish_time_ns)
    return out


def _cli(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    got = capsys.readouterr()
    return code, got.out, got.err


def _rubs(capsys, *args: str) -> tuple[list[dict], str]:
    code, out, err = _cli(capsys, "diagnose", *args, "--json")
    assert code == 0, err
    return [e for e in json.loads(out)["events"] if e["condition"] == "rub"], err


def test_diagnose_takes_the_design_data_from_the_bag(run_dir: Path, tmp_path: Path, capsys) -> None:
    rubs, err = _rubs(capsys, str(run_dir))
    assert err == "" and len(rubs) == 1 and rubs[0]["onset_s"] == pytest.approx(0.05, abs=0.02)
    assert {"value", "detail", "revolution"} <= set(rubs[0]) and rubs[0]["value"] >= 1.0
    assert rubs[0]["detail"].startswith("rub") and rubs[0]["revolution"] >= 0
    old = _copy_without_machine(run_dir, tmp_path / "old")
    rubs, err = _rubs(capsys, str(old))
    assert rubs == [] and len(err.strip().splitlines()) == 1 and "no recorded configuration" in err
    rubs, _ = _rubs(capsys, str(old), "--set", "rub.clearance=0.3e-3")
    assert len(rubs) == 1 and rubs[0]["onset_s"] == pytest.approx(0.05, abs=0.02)
    rubs, _ = _rubs(capsys, str(run_dir), "--set", "rub.clearance=0.45e-3")  # --set on top of the bag's
    assert rubs == []


def test_every_reading_command_takes_a_run_dir_a_bag_dir_or_the_mcap(run_dir: Path, tmp_path: Path,
                                                                     capsys) -> None:
    forms = (run_dir, run_dir / "bag", run_dir / "bag" / "bag_0.mcap")
    results = []
    for i, form in enumerate(forms):
        code, out, err = _cli(capsys, "info", str(form), "--json")
        assert code == 0, err
        info = json.loads(out)
        counts = {t["name"]: t["count"] for t in info["topics"]}
        code, out, err = _cli(capsys, "diagnose", str(form), "--json")
        assert code == 0, err
        events = json.loads(out)["events"]
        code, out, err = _cli(capsys, "score", str(form), "--json")
        assert code == 0, err
        score = json.loads(out)["runs"][0]
        code, _, err = _cli(capsys, "view", str(form), "--rrd", str(tmp_path / f"v{i}.rrd"))
        assert code == 0 and (tmp_path / f"v{i}.rrd").stat().st_size > 0, err
        results.append((counts, events, score["scenario"], score["scores"]["rub"]["detected"]))
    assert results[0] == results[1] == results[2]
    assert results[0][0]["/rig/probes"] == 100 and results[0][2] == "gap_5200" and results[0][3] == 1


def test_info_tells_topics_qos_configuration_and_a_cut(run_dir: Path, tmp_path: Path, capsys) -> None:
    code, out, err = _cli(capsys, "info", str(run_dir))
    assert code == 0 and err == ""
    assert "Status:            complete" in out and "Duration:          1.000000000 s" in out
    assert "/rig/probes" in out and "rotor_rig_msgs/msg/ProbeBlock" in out and "count 100" in out
    assert "reliable, keep_last 1000, volatile" in out and "--set:           rub.clearance=0.0003" in out
    assert "probes:          brg1_x:2:135 brg1_y:2:45" in out
    code, out, _ = _cli(capsys, "info", str(run_dir), "--json")
    info = json.loads(out)
    total = info["message_count"]
    assert info["complete"] and info["configuration"]["overrides"] == ["rub.clearance=0.0003"]
    assert "clearance = 0.0003" in info["configuration"]["config_toml"]
    mcap = run_dir / "bag" / "bag_0.mcap"
    data = mcap.read_bytes()
    cut = tmp_path / "cut" / "x.mcap"
    cut.parent.mkdir()
    cut.write_bytes(data[: len(data) - 200])  # the summary cut off: every message is still readable
    code, out, err = _cli(capsys, "info", str(cut), "--json")
    info = json.loads(out)
    assert code == 1 and not info["complete"] and "cut short after byte" in info["damage"]
    assert info["message_count"] == total and len(err.strip().splitlines()) == 1 and "cut short" in err
    assert info["configuration"]["overrides"] == ["rub.clearance=0.0003"]  # the record opens the file
    code, _, err = _cli(capsys, "info", str(tmp_path / "nothing"))
    assert code == 1 and len(err.strip().splitlines()) == 1 and "no such recording" in err


def _foreign_bag(path: Path) -> Path:
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    with BagWriter(path) as w:
        c = w.add_topic("/chatter", "std_msgs/msg/String")
        for i in range(10):
            w.write(c, 1_700_000_000_000_000_000 + i * 10**8, serialize_message(String(data=str(i))))
    return path


def test_a_foreign_bag_is_no_rig_recording(tmp_path: Path, capsys) -> None:
    bag = _foreign_bag(tmp_path / "foreign")
    code_d, out, err_d = _cli(capsys, "diagnose", str(bag))
    code_v, _, err_v = _cli(capsys, "view", str(bag), "--rrd", str(tmp_path / "x.rrd"))
    assert code_d == code_v == 1 and out == ""
    for err in (err_d, err_v):
        assert len(err.strip().splitlines()) == 1 and "no rig messages" in err, err
    code, out, err = _cli(capsys, "score", str(bag), "--json")
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "no rig messages" in err and str(bag) in err


def test_score_names_a_truncated_scenario_json(run_dir: Path, tmp_path: Path, capsys) -> None:
    run = tmp_path / "run"
    shutil.copytree(run_dir, run)
    text = (run / "scenario.json").read_text()
    (run / "scenario.json").write_text(text[: len(text) // 2])
    code, out, err = _cli(capsys, "score", str(run), "--json")
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert str(run / "scenario.json") in err and "Traceback" not in err


def test_a_bit_flipped_bag_is_one_line_saying_where(run_dir: Path, tmp_path: Path, capsys) -> None:
    data = bytearray((run_dir / "bag" / "bag_0.mcap").read_bytes())
    data[len(data) // 2] ^= 0x40  # inside the chunk of probe data
    bad = tmp_path / "flip" / "bag"
    bad.mkdir(parents=True)
    (bad / "bag_0.mcap").write_bytes(data)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow RuntimeWarning from garbage data fails the test
        results = [_cli(capsys, cmd, str(bad), *extra) for cmd, extra in
                   (("view", ("--rrd", str(tmp_path / "x.rrd"))), ("diagnose", ()), ("info", ()))]
    for code, _, err in results:
        assert code == 1 and len(err.strip().splitlines()) == 1, err
        assert "corrupt at byte " in err and "bag_0.mcap" in err, err


def test_a_cut_bag_is_one_line_saying_where(run_dir: Path, tmp_path: Path, capsys) -> None:
    data = (run_dir / "bag" / "bag_0.mcap").read_bytes()
    run = tmp_path / "cut"
    (run / "bag").mkdir(parents=True)
    (run / "bag" / "bag_0.mcap").write_bytes(data[: len(data) // 2])  # no metadata.yaml either
    for cmd, extra in (("diagnose", ()), ("score", ()), ("view", ("--rrd", str(tmp_path / "x.rrd")))):
        code, out, err = _cli(capsys, cmd, str(run), *extra)
        assert code == 1 and len(err.strip().splitlines()) == 1, (cmd, err)
        assert "bag_0.mcap: cut short after byte " in err and f" of {len(data) // 2}" in err, (cmd, err)
        assert "opcode" not in err
