"""Read a rosbag2 MCAP bag (ours or any other writer's) as raw CDR messages in log-time order.

The reader streams the files record by record instead of seeking to the summary, so a bag cut short by a
crash, or damaged in the middle, yields everything before the damage; `BagStream.error` then says where it
stopped and why. Messages are yielded in log-time order: MCAP only orders them within a chunk, so a
reordering window of ``REORDER_WINDOW_NS`` holds messages back until nothing earlier can still come (rosbag2
and our recorder write in receive order, a few ms apart at most).
"""

from __future__ import annotations

import heapq
import io
import os
import struct
import zlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import yaml
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import StreamReader

from rotor_rig.bag.types import QosProfile
from rotor_rig.errors import BagError

__all__ = ["RECORDING_FORMS", "BagMessage", "BagStream", "BagTopic", "bag_files", "bag_topics",
           "bag_time_range", "committed_counts", "locate_damage", "parse_qos", "resolve_bag"]

REORDER_WINDOW_NS = 2_000_000_000
_MAGIC = b"\x89MCAP0\r\n"
_OPCODES = frozenset(int(o) for o in Opcode)

_HISTORY = {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"}
_RELIABILITY = {0: "system_default", 1: "reliable", 2: "best_effort", 3: "unknown", 4: "best_available"}
_DURABILITY = {0: "system_default", 1: "transient_local", 2: "volatile", 3: "unknown", 4: "best_available"}
_LIVELINESS = {0: "system_default", 1: "automatic", 3: "manual_by_topic", 4: "unknown", 5: "best_available"}


@dataclass(frozen=True)
class BagTopic:
    """A channel of the bag: topic name, ``pkg/msg/Type``, the QoS its publishers offered (or none), and the
    type's schema as recorded (``ros2msg`` text, `rotor_rig.bag.cdr`; ``""`` when the bag has none)."""

    name: str
    type_name: str
    encoding: str
    qos: tuple[QosProfile, ...] = ()
    schema_text: str = field(default="", compare=False, repr=False)


@dataclass(frozen=True)
class BagMessage:
    topic: BagTopic
    log_time_ns: int
    publish_time_ns: int
    data: bytes


RECORDING_FORMS = "a run directory holding bag/, a bag directory or an .mcap file"


def resolve_bag(path: str | os.PathLike[str]) -> Path:
    """The recording a path names: a run directory (holding ``bag/``), a bag directory or an ``.mcap`` file.

    Every command that reads a recording (``view``, ``play``, ``diagnose``, ``score``, ``info``) resolves its
    argument here, so each takes all three forms.

    Returns
    -------
    Path
        The bag directory, or the ``.mcap`` file itself.

    Raises
    ------
    BagError
        Nothing there, or a directory with neither an MCAP file, a ``metadata.yaml`` nor a ``bag/`` in it.
    """
    path = Path(path)
    if path.is_file():
        return path
    if not path.is_dir():
        raise BagError(f"{path}: no such recording ({RECORDING_FORMS})")
    if any(path.glob("*.mcap")) or (path / "metadata.yaml").is_file():
        return path
    if (path / "bag").is_dir():
        return path / "bag"
    raise BagError(f"{path}: no recording in it (expected {RECORDING_FORMS})")


def bag_files(path: str | os.PathLike[str]) -> list[Path]:
    """The MCAP files of a recording (:func:`resolve_bag`): a bag directory's, in ``metadata.yaml`` order
    (else sorted), or a lone ``.mcap``."""
    path = resolve_bag(path)
    if path.is_file():
        return [path]
    meta = path / "metadata.yaml"
    if meta.is_file():
        try:
            info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
            files = [path / p for p in info.get("relative_file_paths", [])]
            if files and all(f.is_file() for f in files):
                return files
        except (yaml.YAMLError, KeyError, TypeError):
            pass  # an unreadable metadata.yaml: the MCAP files themselves still tell everything
    files = sorted(path.glob("*.mcap"))
    if not files:
        raise BagError(f"{path}: no .mcap file in the bag directory")
    return files


def locate_damage(path: str | os.PathLike[str]) -> str | None:
    """Where and how an MCAP file stops being readable, in words, or None when it reads whole.

    ``"cut short after byte N of M"`` (the record starting at N runs past the end of the file, or the file
    ends without its footer) or ``"corrupt at byte N of M (<what>)"``. A walk over the top-level records
    from the header: each record's length must fit in the file, its opcode be one MCAP defines, and a chunk
    must decompress to its stated size and CRC (so it reads every chunk: ~5 s per GB on the 2-core host).
    """
    path = Path(path)
    size = path.stat().st_size
    with path.open("rb") as f:
        if f.read(len(_MAGIC)) != _MAGIC:
            return f"corrupt at byte 0 of {size} (no MCAP magic)"
        pos = len(_MAGIC)
        while pos < size:
            head = f.read(9)
            if pos + len(_MAGIC) == size and head == _MAGIC:
                return None  # the closing magic, after the footer
            if len(head) < 9:
                return f"cut short after byte {pos} of {size}"
            opcode = head[0]
            (length,) = struct.unpack_from("<Q", head, 1)
            if opcode not in _OPCODES:
                return f"corrupt at byte {pos} of {size} (no MCAP record has opcode {opcode:#04x})"
            end = pos + 9 + length
            if end > size:
                f.seek(size - len(_MAGIC))
                if f.read(len(_MAGIC)) == _MAGIC:  # a whole file, yet a record length past it: damage
                    return f"corrupt at byte {pos} of {size} (a record length of {length} bytes)"
                return f"cut short after byte {pos} of {size}"
            if opcode == Opcode.CHUNK:
                why = _chunk_damage(f.read(length))
                if why:
                    return f"corrupt at byte {pos} of {size} ({why})"
            else:
                f.seek(end)
            pos = end
    return f"cut short after byte {size} of {size} (no closing magic)"


def _chunk_damage(body: bytes) -> str:
    """Why a chunk record's body does not check, or ``""``."""
    try:
        chunk = Chunk.read(ReadDataStream(io.BytesIO(body)))
        if chunk.compression == "zstd":
            raw = zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=chunk.uncompressed_size)
        elif chunk.compression == "lz4":
            import lz4.frame

            raw = lz4.frame.decompress(chunk.data)
        else:
            raw = chunk.data
    except Exception as e:  # noqa: BLE001 - any failure to decode is the damage we describe
        return f"a chunk that does not decompress: {' '.join(str(e).split()) or type(e).__name__}"
    if len(raw) != chunk.uncompressed_size:
        return "a chunk whose contents do not match its size"
    if chunk.uncompressed_crc and zlib.crc32(raw) != chunk.uncompressed_crc:
        return "a chunk whose contents fail their CRC"
    return ""


def parse_qos(text: str) -> tuple[QosProfile, ...]:
    """rosbag2's ``offered_qos_profiles`` YAML (names as in Jazzy, or the enum integers of older writers)."""
    if not text:
        return ()
    try:
        items = yaml.safe_load(text) or []
        out = []
        for d in items:
            def duration(v) -> int:
                if isinstance(v, dict):
                    return min(int(v.get("sec", 0)) * 1_000_000_000 + int(v.get("nsec", 0)), 2**63 - 1)
                return 2**63 - 1

            def name(v, table) -> str:
                return table.get(v, "unknown") if isinstance(v, int) else str(v)

            out.append(QosProfile(history=name(d.get("history", 1), _HISTORY), depth=int(d.get("depth", 10)),
                                  reliability=name(d.get("reliability", 1), _RELIABILITY),
                                  durability=name(d.get("durability", 2), _DURABILITY),
                                  deadline_ns=duration(d.get("deadline")),
                                  lifespan_ns=duration(d.get("lifespan")),
                                  liveliness=name(d.get("liveliness", 1), _LIVELINESS),
                                  liveliness_lease_duration_ns=duration(d.get("liveliness_lease_duration")),
                                  avoid_ros_namespace_conventions=bool(d.get("avoid_ros_namespace_conventions"))))
        return tuple(out)
    except (yaml.YAMLError, TypeError, ValueError, AttributeError, BagError):
        return ()  # unreadable QoS: the player falls back to its defaults


@dataclass
class BagStream:
    """Iterate a bag's messages in log-time order; afterwards `error` says where reading stopped, if it did.

    Parameters
    ----------
    path : str or os.PathLike
        Bag directory or ``.mcap`` file.
    topics : sequence of str, optional
        Only these topics.
    start_ns : int, optional
        Skip messages logged before this time (ns).

    Attributes
    ----------
    topics_seen : dict of str to BagTopic
        Channels met so far (all of them once iteration ended).
    error : str or None
        When a file could not be read to its end, ``"<file>: cut short after byte N of M"`` or
        ``"<file>: corrupt at byte N of M (<what>)"`` (`locate_damage`).
    """

    path: str | os.PathLike[str]
    topics: Sequence[str] | None = None
    start_ns: int | None = None
    topics_seen: dict[str, BagTopic] = field(default_factory=dict)
    error: str | None = None

    def __iter__(self) -> Iterator[BagMessage]:
        heap: list[tuple[int, int, BagMessage]] = []
        order = 0
        latest = -(2**63)
        for msg in self._file_order():
            latest = max(latest, msg.log_time_ns)
            heapq.heappush(heap, (msg.log_time_ns, order, msg))
            order += 1
            while heap and heap[0][0] <= latest - REORDER_WINDOW_NS:
                yield heapq.heappop(heap)[2]
        while heap:
            yield heapq.heappop(heap)[2]

    def _file_order(self) -> Iterator[BagMessage]:
        wanted = set(self.topics) if self.topics else None
        for path in bag_files(self.path):
            schemas: dict[int, Schema] = {}
            channels: dict[int, BagTopic] = {}
            with path.open("rb") as f:
                # CRCs checked, so a damaged chunk stops the stream instead of yielding garbage.
                reader = StreamReader(f, skip_magic=False, emit_chunks=False, validate_crcs=True)
                try:
                    for record in reader.records:
                        if isinstance(record, Schema):
                            schemas[record.id] = record
                        elif isinstance(record, Channel):
                            schema = schemas.get(record.schema_id)
                            topic = BagTopic(record.topic, schema.name if schema else "",
                                             record.message_encoding,
                                             parse_qos(record.metadata.get("offered_qos_profiles", "")),
                                             _schema_text(schema))
                            channels[record.id] = topic
                            self.topics_seen.setdefault(topic.name, topic)
                        elif isinstance(record, Message):
                            topic = channels.get(record.channel_id)
                            if topic is None or (wanted is not None and topic.name not in wanted):
                                continue
                            if self.start_ns is not None and record.log_time < self.start_ns:
                                continue
                            yield BagMessage(topic, record.log_time, record.publish_time, bytes(record.data))
                except (McapError, EOFError, ValueError, OSError, KeyError, IndexError, struct.error,
                        zstandard.ZstdError) as e:
                    # The reader's own message ("unknown (opcode 45) record has length ... exceeds limit")
                    # names no place; a walk over the records does.
                    why = " ".join(str(e).split()) or type(e).__name__
                    # A record that fails to decode though no CRC says so (a writer that leaves chunk CRCs
                    # out): the stream stood at the end of it, or of the chunk holding it.
                    where = f"corrupt at a record ending by byte {f.tell()} of {path.stat().st_size} ({why})"
                    self.error = f"{path}: {locate_damage(path) or where}"
                    return


def _schema_text(schema: Schema | None) -> str:
    """A ``ros2msg`` schema's text (``""`` for none, or for another encoding)."""
    if schema is None or schema.encoding != "ros2msg":
        return ""
    return schema.data.decode("utf-8", errors="replace")


def bag_topics(path: str | os.PathLike[str]) -> dict[str, BagTopic]:
    """The bag's channels, from each file's summary, or by a scan where a file has none (cut short)."""
    out: dict[str, BagTopic] = {}
    for file in bag_files(path):
        try:
            with file.open("rb") as f:
                summary = make_reader(f).get_summary()
        except (McapError, EOFError, ValueError, OSError, KeyError, IndexError, struct.error):
            summary = None
        if summary is None:
            stream = BagStream(file, topics=["\0"])  # no such topic: a scan that only collects channels
            for _ in stream:
                pass
            for name, topic in stream.topics_seen.items():
                out.setdefault(name, topic)
            continue
        for ch in summary.channels.values():
            schema = summary.schemas.get(ch.schema_id)
            out.setdefault(ch.topic, BagTopic(ch.topic, schema.name if schema else "", ch.message_encoding,
                                              parse_qos(ch.metadata.get("offered_qos_profiles", "")),
                                              _schema_text(schema)))
    return out


def bag_time_range(path: str | os.PathLike[str]) -> tuple[int, int] | None:
    """(first, last) log time (ns) over the recording's files, from their summaries; None when a file has
    none (cut short) or the bag holds no message."""
    lo, hi = None, None
    for file in bag_files(path):
        try:
            with file.open("rb") as f:
                summary = make_reader(f).get_summary()
        except (McapError, EOFError, ValueError, OSError, KeyError, IndexError, struct.error):
            return None
        if summary is None or summary.statistics is None:
            return None
        st = summary.statistics
        if st.message_count:
            lo = st.message_start_time if lo is None else min(lo, st.message_start_time)
            hi = st.message_end_time if hi is None else max(hi, st.message_end_time)
    return None if lo is None else (lo, hi)


def committed_counts(bag_dir: str | os.PathLike[str]) -> dict[str, int]:
    """Messages per topic in a bag directory's ``metadata.yaml`` as last committed: what a live recorder has
    stored so far (``{}`` while there is none, or while it is being replaced)."""
    try:
        info = yaml.safe_load((Path(bag_dir) / "metadata.yaml").read_text(encoding="utf-8"))
        topics = info["rosbag2_bagfile_information"]["topics_with_message_count"]
        return {t["topic_metadata"]["name"]: int(t["message_count"]) for t in topics}
    except (OSError, KeyError, TypeError, ValueError, yaml.YAMLError):
        return {}
