"""BagWriter output read back by rosbags and mcap, recovery after a cut, and writers killed mid-recording.

Messages are compared decoded, never as raw bytes: Fast-CDR does not zero its padding.
"""

from __future__ import annotations

import array
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from builtin_interfaces.msg import Time
from mcap.reader import make_reader
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore
from rotor_rig_msgs.msg import ProbeBlock
from sensor_msgs.msg import TimeReference
from std_msgs.msg import String

from rotor_rig.bag import BagWriter, QosProfile, message_definition, recover_bag
from rotor_rig.errors import BagError

HERE = Path(__file__).parent
T0_NS = 1_700_000_000_000_000_000
PROBE_QOS = QosProfile(depth=100, reliability="best_effort")


def probe_block(i: int, n_channels: int = 4, n: int = 256) -> ProbeBlock:
    msg = ProbeBlock()
    msg.header.stamp = Time(sec=1_700_000_000 + i // 100, nanosec=(i % 100) * 10_000_000)
    msg.header.frame_id = "rig"
    msg.sample_rate_hz = 25_600.0
    msg.channel_names = [f"probe{c}" for c in range(n_channels)]
    msg.mounting_angles_deg = [45.0 + 90.0 * (c % 2) for c in range(n_channels)]
    msg.nodes = [3 + c for c in range(n_channels)]
    msg.units = "m"
    msg.samples_per_channel = n
    msg.data = array.array("d", (c + 1e-6 * (i * n + k) for c in range(n_channels) for k in range(n)))
    msg.first_sample_index = i * n
    return msg


def time_reference(i: int) -> TimeReference:
    msg = TimeReference()
    msg.header.stamp = Time(sec=i, nanosec=7)
    msg.header.frame_id = "gps"
    msg.time_ref = Time(sec=100 + i, nanosec=1000 * i)
    msg.source = f"src{i}"
    return msg


def write_mixed_bag(path: Path) -> None:
    """5 Strings, 3 TimeReferences and 4 ProbeBlocks, interleaved, with one log time out of order."""
    with BagWriter(path, name="mixed") as bag:
        chatter = bag.add_topic("/chatter", "std_msgs/msg/String")
        timeref = bag.add_topic("/timeref", "sensor_msgs/TimeReference")
        probes = bag.add_topic("/rig/probes", "rotor_rig_msgs/msg/ProbeBlock", qos=PROBE_QOS)
        for i in range(5):
            bag.write(chatter, T0_NS + i * 1000, serialize_message(String(data=f"hello {i}")))
        for i in range(3):
            bag.write("/timeref", T0_NS + 10 + i * 1000, serialize_message(time_reference(i)))
        assert timeref == 2
        for i in (0, 1, 3, 2):  # MCAP allows log times out of order; readers sort them
            bag.write(probes, T0_NS + 20 + i * 1000, serialize_message(probe_block(i)), T0_NS + i)


def assert_probe_equal(got: object, want: ProbeBlock) -> None:
    assert got.header.stamp.sec == want.header.stamp.sec
    assert got.header.stamp.nanosec == want.header.stamp.nanosec
    assert got.header.frame_id == want.header.frame_id
    assert list(got.channel_names) == list(want.channel_names)
    assert list(got.mounting_angles_deg) == list(want.mounting_angles_deg)
    assert list(got.nodes) == list(want.nodes)
    assert got.units == want.units
    assert got.samples_per_channel == want.samples_per_channel
    assert list(got.data) == list(want.data)
    assert got.first_sample_index == want.first_sample_index


def test_rosbag2_reader_decodes_every_type(tmp_path: Path) -> None:
    write_mixed_bag(tmp_path / "bag")
    with Reader(tmp_path / "bag") as reader:
        assert reader.message_count == 12
        assert {c.topic: c.msgcount for c in reader.connections} == {
            "/chatter": 5,
            "/timeref": 3,
            "/rig/probes": 4,
        }
        got: dict[str, list[tuple[int, object]]] = {}
        types = {"/chatter": String, "/timeref": TimeReference, "/rig/probes": ProbeBlock}
        for conn, t, raw in reader.messages():
            got.setdefault(conn.topic, []).append((t, deserialize_message(raw, types[conn.topic])))
        probe = next(c for c in reader.connections if c.topic == "/rig/probes")
        assert probe.ext.offered_qos_profiles[0].depth == 100
        assert probe.ext.offered_qos_profiles[0].reliability.name == "BEST_EFFORT"
    assert [m.data for _, m in got["/chatter"]] == [f"hello {i}" for i in range(5)]
    assert [(m.time_ref.sec, m.time_ref.nanosec, m.source) for _, m in got["/timeref"]] == [
        (100 + i, 1000 * i, f"src{i}") for i in range(3)
    ]
    assert [t for t, _ in got["/rig/probes"]] == [T0_NS + 20 + i * 1000 for i in range(4)]
    for i, (_, msg) in enumerate(got["/rig/probes"]):
        assert_probe_equal(msg, probe_block(i))


def test_anyreader_decodes_with_the_bag_schemas(tmp_path: Path) -> None:
    write_mixed_bag(tmp_path / "bag")
    # ProbeBlock is not in the Jazzy store: AnyReader has to learn it from the bag's ros2msg schema.
    for path in (tmp_path / "bag", tmp_path / "bag" / "mixed_0.mcap"):
        with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
            decoded = [(c.topic, reader.deserialize(raw, c.msgtype)) for c, _, raw in reader.messages()]
        probes = [m for topic, m in decoded if topic == "/rig/probes"]
        assert len(decoded) == 12 and len(probes) == 4
        for i, msg in enumerate(probes):
            assert_probe_equal(msg, probe_block(i))
        refs = [m for topic, m in decoded if topic == "/timeref"]
        assert [(m.header.stamp.sec, m.header.frame_id, m.source) for m in refs] == [
            (i, "gps", f"src{i}") for i in range(3)
        ]


def test_metadata_yaml_counts_and_qos(tmp_path: Path) -> None:
    write_mixed_bag(tmp_path / "bag")
    info = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["message_count"] == 12
    assert info["relative_file_paths"] == ["mixed_0.mcap"]
    assert info["starting_time"]["nanoseconds_since_epoch"] == T0_NS
    assert info["duration"]["nanoseconds"] == 4000  # /chatter message 4 is the last
    assert info["files"][0]["message_count"] == 12
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert {k: t["message_count"] for k, t in topics.items()} == {
        "/chatter": 5,
        "/timeref": 3,
        "/rig/probes": 4,
    }
    probe = topics["/rig/probes"]["topic_metadata"]
    assert probe["type"] == "rotor_rig_msgs/msg/ProbeBlock"
    assert probe["type_description_hash"].startswith("RIHS01_")
    assert probe["offered_qos_profiles"] == [
        {
            "history": "keep_last",
            "depth": 100,
            "reliability": "best_effort",
            "durability": "volatile",
            "deadline": {"sec": 9223372036, "nsec": 854775807},
            "lifespan": {"sec": 9223372036, "nsec": 854775807},
            "liveliness": "automatic",
            "liveliness_lease_duration": {"sec": 9223372036, "nsec": 854775807},
            "avoid_ros_namespace_conventions": False,
        }
    ]
    assert not list((tmp_path / "bag").glob("*.tmp"))


def test_bare_mcap_schema_and_channel_metadata(tmp_path: Path) -> None:
    write_mixed_bag(tmp_path / "bag")
    with open(tmp_path / "bag" / "mixed_0.mcap", "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary.statistics.message_count == 12
        schemas = {s.name: s for s in summary.schemas.values()}
        text = schemas["sensor_msgs/msg/TimeReference"].data.decode()
        sep = "=" * 80
        assert f"{sep}\nMSG: std_msgs/Header\n" in text and f"{sep}\nMSG: builtin_interfaces/Time\n" in text
        assert text.count("MSG: builtin_interfaces/Time") == 1  # Header's Time and time_ref share one entry
        assert all(s.encoding == "ros2msg" for s in schemas.values())
        channels = {c.topic: c for c in summary.channels.values()}
        probe = channels["/rig/probes"]
        assert probe.message_encoding == "cdr"
        hash_ = message_definition("rotor_rig_msgs/msg/ProbeBlock").type_hash
        assert probe.metadata["topic_type_hash"] == hash_
        assert yaml.safe_load(probe.metadata["offered_qos_profiles"])[0]["reliability"] == "best_effort"
        assert [m.name for m in reader.iter_metadata()] == ["rosbag2"]
        meta = next(reader.iter_metadata()).metadata["serialized_metadata"]
        assert yaml.safe_load(meta)["message_count"] == 12
        decoded = [
            deserialize_message(m.data, String).data for _, ch, m in reader.iter_messages() if ch.id == 1
        ]
        assert decoded == [f"hello {i}" for i in range(5)]
        assert len(summary.chunk_indexes) >= 1
        assert all(c.compression == "zstd" for c in summary.chunk_indexes)


def test_errors_name_the_problem(tmp_path: Path) -> None:
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("")
    with pytest.raises(BagError, match="exists and is not empty"):
        BagWriter(tmp_path / "full")
    with pytest.raises(BagError, match="flush_interval_s"):
        BagWriter(tmp_path / "b0", flush_interval_s=0)
    bag = BagWriter(tmp_path / "b1", max_backwards_s=1.0)
    with pytest.raises(BagError, match="unknown message type nope_msgs/msg/Nope"):
        bag.add_topic("/x", "nope_msgs/msg/Nope")
    with pytest.raises(BagError, match="expected 'pkg/msg/Type'"):
        bag.add_topic("/x", "String")
    cid = bag.add_topic("/x", "std_msgs/msg/String")
    with pytest.raises(BagError, match="already in the bag"):
        bag.add_topic("/x", "std_msgs/msg/String")
    with pytest.raises(BagError, match="unknown topic '/y'.*known: '/x'"):
        bag.write("/y", 0, b"")
    data = serialize_message(String(data="a"))
    bag.write(cid, 5_000_000_000, data)
    bag.write(cid, 4_500_000_000, data)  # within max_backwards_s
    with pytest.raises(BagError, match="before the latest"):
        bag.write(cid, 3_000_000_000, data)
    with pytest.raises(BagError, match=r"times must be ints in \[0, 2\*\*64\)"):
        bag.write(cid, -1, data)
    with pytest.raises(BagError, match="times must be ints"):
        bag.write(cid, 5.5e9, data)
    bag.close()
    bag.close()  # idempotent
    with pytest.raises(BagError, match="write\\(\\) on a closed bag"):
        bag.write(cid, 6_000_000_000, data)
    with pytest.raises(BagError, match="QoS reliability"):
        QosProfile(reliability="sometimes")
    with Reader(tmp_path / "b1") as reader:
        assert reader.message_count == 2


def test_exit_on_exception_leaves_a_complete_bag(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError, match="boom"), BagWriter(tmp_path / "bag") as bag:
        cid = bag.add_topic("/chatter", "std_msgs/msg/String")
        for i in range(50):
            bag.write(cid, T0_NS + i, serialize_message(String(data=str(i))))
        raise RuntimeError("boom")
    with Reader(tmp_path / "bag") as reader:
        assert [deserialize_message(raw, String).data for _, _, raw in reader.messages()] == [
            str(i) for i in range(50)
        ]


def test_bag_is_readable_between_commits(tmp_path: Path) -> None:
    bag = BagWriter(tmp_path / "bag", flush_interval_s=0.2, chunk_size=2000)
    cid = bag.add_topic("/chatter", "std_msgs/msg/String")
    for i in range(300):
        bag.write(cid, T0_NS + i, serialize_message(String(data=str(i))))
    time.sleep(0.6)  # the background thread commits the rest without another write
    with Reader(tmp_path / "bag") as reader:  # while the writer is still open
        assert reader.message_count == 300
        assert sum(1 for _ in reader.messages()) == 300
    bag.close()


def test_close_from_inside_write_is_deferred_to_its_end(tmp_path: Path) -> None:
    """What a signal handler calling close() in the middle of write() does: the write completes first."""
    bag = BagWriter(tmp_path / "bag")
    cid = bag.add_topic("/chatter", "std_msgs/msg/String")
    payload = serialize_message(String(data="last"))

    class ClosesWhileMeasured(bytes):
        def __len__(self) -> int:  # write() measures the payload inside its critical section
            bag.close()
            assert not bag.closed  # deferred
            return super().__len__()

    bag.write(cid, T0_NS, ClosesWhileMeasured(payload))
    assert bag.closed
    with pytest.raises(BagError, match="closed bag"):
        bag.write(cid, T0_NS + 1, payload)
    assert read_strings(tmp_path / "bag") == ["last"]


def test_commits_past_the_index_budget_still_read(tmp_path: Path) -> None:
    bag = BagWriter(tmp_path / "bag", flush_interval_s=0.05, chunk_size=500, max_interim_index_bytes=0)
    cid = bag.add_topic("/chatter", "std_msgs/msg/String")
    for i in range(200):
        bag.write(cid, T0_NS + i, serialize_message(String(data=str(i))))
    bag.flush()
    mcap = tmp_path / "bag" / "bag_0.mcap"
    with open(mcap, "rb") as f:
        reader = make_reader(f)
        assert reader.get_summary().chunk_indexes == []  # left out before close()
        assert sum(1 for _ in reader.iter_messages()) == 200  # mcap falls back to a linear scan
    assert read_strings(tmp_path / "bag") == [str(i) for i in range(200)]
    bag.close()
    with open(mcap, "rb") as f:
        assert len(make_reader(f).get_summary().chunk_indexes) > 10
    assert read_strings(tmp_path / "bag") == [str(i) for i in range(200)]


def read_strings(bag_dir: Path) -> list[str]:
    with Reader(bag_dir) as reader:
        assert reader.message_count == sum(c.msgcount for c in reader.connections)
        return [deserialize_message(raw, String).data for _, _, raw in reader.messages()]


@pytest.mark.parametrize("cut", [1, 37, 500, 5000, "last_chunk_middle", "after_last_chunk"])
def test_recover_bag_after_a_cut(tmp_path: Path, cut: int | str) -> None:
    with BagWriter(tmp_path / "bag", chunk_size=4000) as bag:
        cid = bag.add_topic("/chatter", "std_msgs/msg/String")
        for i in range(1000):
            bag.write(cid, T0_NS + i * 10_000_000, serialize_message(String(data=str(i))))
    mcap = tmp_path / "bag" / "bag_0.mcap"
    with open(mcap, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    last = chunks[-1]
    size = {
        "last_chunk_middle": last.chunk_start_offset + last.chunk_length // 2,
        "after_last_chunk": last.chunk_start_offset + last.chunk_length + 3,  # its indexes cut off
    }.get(cut) or mcap.stat().st_size - int(cut)
    os.truncate(mcap, size)
    n = recover_bag(tmp_path / "bag")
    expected = 1000 if cut in (1, 37, 500, "after_last_chunk") else None
    strings = read_strings(tmp_path / "bag")
    assert len(strings) == n
    assert strings == [str(i) for i in range(n)]
    if expected is not None:
        assert n == expected
    else:
        assert 900 < n < 1000
    assert n == recover_bag(tmp_path / "bag")  # idempotent
    with AnyReader([mcap], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        assert sum(1 for _ in reader.messages()) == n


def start_writer(bag_dir: Path, mode: str) -> subprocess.Popen[str]:
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(HERE.parents[1]), os.environ.get("PYTHONPATH", "")]),
    }
    return subprocess.Popen(
        [sys.executable, str(HERE / "_bag_writer.py"), str(bag_dir), mode],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def accepted_after(proc: subprocess.Popen[str], run_s: float, sig: int) -> tuple[int, int]:
    """Let the writer run for run_s after its first message, signal it; (messages accepted, exit code)."""
    assert proc.stdout is not None
    first = proc.stdout.readline()
    assert first.strip() == "1", proc.stderr.read() if proc.stderr else ""
    time.sleep(run_s)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=30)
    lines = [first, *out.splitlines()]
    return int(lines[-1]), proc.returncode


def test_sigkill_loses_at_most_about_one_second(tmp_path: Path) -> None:
    bag_dir = tmp_path / "bag"
    accepted, rc = accepted_after(start_writer(bag_dir, "plain"), 2.5, signal.SIGKILL)
    assert rc == -signal.SIGKILL
    assert accepted > 200
    copy = tmp_path / "copy"
    shutil.copytree(bag_dir, copy)
    try:
        strings = read_strings(bag_dir)  # as it is, unless the kill hit a commit write
        how = "as it was"
    except Exception:
        recover_bag(bag_dir)
        strings = read_strings(bag_dir)
        how = "after recover_bag"
    print(f"\nSIGKILL: {accepted} accepted, {len(strings)} read back {how}")
    # 100 messages/s for the 1 s flush interval, the background thread's period (0.25 s), and slack for a
    # loaded machine (a late writer catches up in a burst).
    assert accepted - 150 <= len(strings) <= accepted + 1
    assert strings == [str(i) for i in range(len(strings))]
    assert recover_bag(copy) == len(strings)
    assert read_strings(copy) == strings


@pytest.mark.parametrize(("mode", "sig"), [("plain", signal.SIGINT), ("handler", signal.SIGTERM)])
def test_signal_that_closes_loses_nothing(tmp_path: Path, mode: str, sig: int) -> None:
    bag_dir = tmp_path / "bag"
    accepted, rc = accepted_after(start_writer(bag_dir, mode), 1.7, sig)
    assert rc == 0
    strings = read_strings(bag_dir)
    # The signal may land after a write returned and before the child printed its count.
    assert len(strings) in (accepted, accepted + 1)
    assert strings == [str(i) for i in range(len(strings))]


def test_throughput_probe_blocks(tmp_path: Path) -> None:
    n_messages = 10_000
    # Random samples barely compress, like probe noise; 1000 distinct blocks (16 MB) outrun zstd's window.
    rng = random.Random(1)
    blocks = []
    for i in range(1000):
        msg = probe_block(i, n_channels=8, n=1)
        msg.samples_per_channel = 256
        msg.data = array.array("d", (rng.gauss(0.0, 1e-5) for _ in range(8 * 256)))
        blocks.append(serialize_message(msg))
    t0 = time.perf_counter()
    with BagWriter(tmp_path / "bag") as bag:
        cid = bag.add_topic("/rig/probes", "rotor_rig_msgs/msg/ProbeBlock", qos=PROBE_QOS)
        for i in range(n_messages):
            bag.write(cid, T0_NS + i * 10_000_000, blocks[i % len(blocks)])
    elapsed = time.perf_counter() - t0
    size_mb = (tmp_path / "bag" / "bag_0.mcap").stat().st_size / 1e6
    print(
        f"\nBagWriter: {n_messages} ProbeBlocks (8 x 256 float64, {len(blocks[0])} B) in {elapsed:.2f} s = "
        f"{n_messages / elapsed:,.0f} messages/s, {size_mb:.1f} MB"
    )
    with Reader(tmp_path / "bag") as reader:
        assert reader.message_count == n_messages
