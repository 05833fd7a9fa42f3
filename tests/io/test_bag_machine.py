"""What a bag says about itself: log times from the messages' stamps, the machine record, one way to name a
recording, and where a damaged bag stops reading."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from std_msgs.msg import String

from rotor_rig.bag import BagWriter, message_definition, recover_bag
from rotor_rig.bag.reader import BagStream, bag_files, locate_damage, resolve_bag
from rotor_rig.bag.rig import (
    CONFIG_RECORD,
    bag_config,
    has_head_stamp,
    head_stamp_ns,
    machine_record,
    read_machine,
)
from rotor_rig.config import load_config
from rotor_rig.errors import BagError

OVERRIDES = ["rub.clearance=0.3e-3"]


def _machine() -> dict[str, str]:
    return machine_record(load_config(None, OVERRIDES), overrides=OVERRIDES)


def _write(bag: Path, n: int = 200, machine: dict[str, str] | None = None, pad: int = 0) -> None:
    kw = {} if machine is None else {"metadata": {CONFIG_RECORD: machine},
                                     "custom_data": {f"{CONFIG_RECORD}.{k}": v for k, v in machine.items()}}
    with BagWriter(bag, chunk_size=4096, **kw) as w:
        c = w.add_topic("/chatter", "std_msgs/msg/String")
        for i in range(n):
            w.write(c, 1_000_000 + i * 10_000_000, serialize_message(String(data=f"{i}" + "x" * pad)))


def test_every_rig_type_but_the_commands_is_logged_at_its_stamp() -> None:
    from nodes import convert, topics

    for t in topics.RECORDED:
        msg = t.msgtype()
        stamped = has_head_stamp(message_definition(t.type_name).text)
        assert stamped == (t not in (topics.SPEED_COMMAND, topics.FAULT_COMMAND)), t.name
        if not stamped:
            continue  # logged at its receive time
        field = msg.clock if t is topics.CLOCK else msg.header.stamp
        field.sec, field.nanosec = 12, 345_678_901
        assert head_stamp_ns(serialize_message(msg)) == 12_345_678_901, t.name
    kp = convert.keyphasor_to_msg(0.123456789)
    assert head_stamp_ns(serialize_message(kp)) == convert.stamp_ns(kp.time_ref)  # the pulse instant
    assert head_stamp_ns(b"\x00\x01\x00\x00" + (-1).to_bytes(4, "little", signed=True) + bytes(4)) is None
    assert head_stamp_ns(b"\x00\x01") is None


def test_the_machine_is_a_metadata_record_and_custom_data(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    _write(bag, machine=_machine())
    with bag_files(bag)[0].open("rb") as f:
        records = {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}
    assert set(records) == {CONFIG_RECORD, "rosbag2"} and records[CONFIG_RECORD] == _machine()
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["custom_data"][f"{CONFIG_RECORD}.overrides"] == '["rub.clearance=0.3e-3"]'
    with AnyReader([bag]) as reader:  # an independent reader still opens it
        assert sum(1 for _ in reader.messages()) == 200
    assert read_machine(bag) == _machine()
    assert bag_config(bag).rub.clearance == pytest.approx(0.3e-3)
    assert bag_config(bag, None, ["rub.clearance=0.5e-3"]).rub.clearance == pytest.approx(0.5e-3)
    (bag / "metadata.yaml").unlink()  # the MCAP record alone is enough
    assert read_machine(bag) == _machine()


def test_a_bag_without_the_record_falls_back_to_the_preset_with_one_warning(tmp_path: Path) -> None:
    bag = tmp_path / "old"
    _write(bag)
    said: list[str] = []
    assert read_machine(bag) is None
    cfg = bag_config(bag, warn=said.append)
    assert cfg == load_config() and len(said) == 1 and "no recorded configuration" in said[0]
    assert bag_config(bag, None, OVERRIDES, warn=said.append).rub.clearance == pytest.approx(0.3e-3)


def test_bad_metadata_fails_at_construction(tmp_path: Path) -> None:
    for kw in ({"metadata": {"rosbag2": {"a": "b"}}}, {"metadata": {"x": {"a": 1}}},
               {"custom_data": {"a": 1.0}}, {"metadata": "text"}):
        with pytest.raises(BagError):
            BagWriter(tmp_path / "never", **kw)
    assert not (tmp_path / "never").exists()


def test_recover_keeps_the_machine(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    _write(bag, machine=_machine())
    mcap = bag_files(bag)[0]
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) - 300])  # the summary and footer cut off
    assert recover_bag(bag) == 200
    assert read_machine(bag) == _machine()
    with mcap.open("rb") as f:
        assert {m.name for m in make_reader(f).iter_metadata()} == {CONFIG_RECORD, "rosbag2"}


def test_a_recording_is_named_by_its_run_dir_bag_dir_or_mcap(tmp_path: Path) -> None:
    run = tmp_path / "run"
    _write(run / "bag")
    mcap = run / "bag" / "bag_0.mcap"
    assert resolve_bag(run) == run / "bag" and resolve_bag(run / "bag") == run / "bag"
    assert resolve_bag(mcap) == mcap
    for form in (run, run / "bag", mcap):
        assert bag_files(form) == [mcap] and sum(1 for _ in BagStream(form)) == 200
    with pytest.raises(BagError, match="no such recording"):
        resolve_bag(tmp_path / "nothing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match="no recording in it"):
        resolve_bag(tmp_path / "empty")


def test_a_cut_or_corrupt_bag_says_where(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    _write(bag, n=400, pad=500)  # several chunks
    data = bag_files(bag)[0].read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    stream = BagStream(cut)
    n_cut = sum(1 for _ in stream)
    assert 0 < n_cut < 400
    assert stream.error is not None and "cut short after byte " in stream.error
    assert "opcode" not in stream.error
    assert stream.error.endswith(f" of {len(data) // 2}")
    flipped = bytearray(data)
    flipped[len(data) // 2] ^= 0x40
    bad = tmp_path / "flip.mcap"
    bad.write_bytes(flipped)
    stream = BagStream(bad)
    n_bad = sum(1 for _ in stream)
    assert n_bad < 400 and stream.error is not None and "corrupt at byte " in stream.error, stream.error
    where = int(stream.error.split("corrupt at byte ")[1].split()[0])
    assert where <= len(data) // 2 and locate_damage(bad) in stream.error
