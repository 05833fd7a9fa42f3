"""rotor_rig.bag.reader: log-time order, topics and QoS, and bags cut short."""

from __future__ import annotations

from pathlib import Path

import pytest

from rotor_rig.bag import BagWriter, QosProfile
from rotor_rig.bag.reader import BagStream, bag_files, bag_topics, committed_counts, parse_qos
from rotor_rig.errors import BagError


def _string_cdr(text: str) -> bytes:
    """std_msgs/String in CDR: encapsulation header, uint32 length with the NUL, the bytes."""
    raw = text.encode() + b"\0"
    return b"\x00\x01\x00\x00" + len(raw).to_bytes(4, "little") + raw


def _write(bag: Path, n: int = 50, pad: int = 0) -> None:
    with BagWriter(bag) as w:
        a = w.add_topic("/a", "std_msgs/msg/String", QosProfile(depth=7, durability="transient_local"))
        b = w.add_topic("/b", "std_msgs/msg/String", QosProfile(reliability="best_effort"))
        for i in range(n):
            # /b is written a little out of order, as a recorder receiving from two publishers would.
            w.write(a, 1_000 + 10 * i, _string_cdr(f"a{i}" + " " * pad))
            w.write(b, 1_000 + 10 * i - 5 if i % 2 else 1_000 + 10 * i + 3, _string_cdr(f"b{i}" + " " * pad))


def test_messages_come_in_log_time_order_with_their_topics(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    _write(bag)
    stream = BagStream(bag)
    msgs = list(stream)
    assert stream.error is None
    times = [m.log_time_ns for m in msgs]
    assert times == sorted(times) and len(msgs) == 100
    assert [m.data for m in msgs if m.topic.name == "/a"][:2] == [_string_cdr("a0"), _string_cdr("a1")]
    topics = bag_topics(bag)
    assert set(topics) == {"/a", "/b"}
    assert topics["/a"].type_name == "std_msgs/msg/String" and topics["/a"].encoding == "cdr"
    assert topics["/a"].qos[0].depth == 7 and topics["/a"].qos[0].durability == "transient_local"
    assert topics["/b"].qos[0].reliability == "best_effort"
    only_a = list(BagStream(bag, topics=["/a"], start_ns=1_200))
    assert {m.topic.name for m in only_a} == {"/a"} and only_a[0].log_time_ns == 1_200


def test_a_cut_bag_yields_what_came_before_and_says_where_it_stopped(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    _write(bag, n=2000, pad=2000)  # 8 MB: several chunks
    mcap = bag_files(bag)[0]
    cut = tmp_path / "cut.mcap"
    data = mcap.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    stream = BagStream(cut)
    msgs = list(stream)
    assert stream.error is not None and "cut short after byte" in stream.error and str(cut) in stream.error
    assert 0 < len(msgs) < 4000
    assert set(bag_topics(cut)) == {"/a", "/b"}  # no summary: found by a scan


def test_parse_qos_reads_names_and_the_integers_of_older_writers() -> None:
    named = parse_qos("- history: keep_last\n  depth: 5\n  reliability: best_effort\n"
                      "  durability: volatile\n")
    assert named[0] == QosProfile(depth=5, reliability="best_effort")
    old = parse_qos("- history: 1\n  depth: 3\n  reliability: 1\n  durability: 1\n"
                    "  deadline: {sec: 1, nsec: 5}\n")
    q = old[0]
    assert (q.history, q.reliability, q.durability) == ("keep_last", "reliable", "transient_local")
    assert old[0].deadline_ns == 1_000_000_005
    assert parse_qos("") == () and parse_qos("::: not yaml") == ()


def test_bag_files_errors_name_the_path(tmp_path: Path) -> None:
    with pytest.raises(BagError, match="missing: no such recording"):
        bag_files(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match="empty: no recording in it"):
        bag_files(tmp_path / "empty")
    (tmp_path / "empty" / "metadata.yaml").write_text("")
    with pytest.raises(BagError, match="no .mcap"):
        bag_files(tmp_path / "empty")


def test_committed_counts_read_metadata_yaml(tmp_path: Path) -> None:
    assert committed_counts(tmp_path / "nothing") == {}
    bag = tmp_path / "bag"
    _write(bag, n=7)
    assert committed_counts(bag) == {"/a": 7, "/b": 7}
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: [")  # caught mid-replace
    assert committed_counts(bag) == {}


def test_topics_declared_without_a_commit_are_listed_from_the_next(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    with BagWriter(bag, flush_interval_s=1e9) as w:
        a = w.add_topic("/a", "std_msgs/msg/String")
        w.add_topic("/b", "std_msgs/msg/String", commit=False)
        assert committed_counts(bag) == {"/a": 0}
        w.flush()
        assert committed_counts(bag) == {"/a": 0, "/b": 0}
        w.write(a, 1, _string_cdr("x"))
    assert committed_counts(bag) == {"/a": 1, "/b": 0}
    assert set(bag_topics(bag)) == {"/a", "/b"}
