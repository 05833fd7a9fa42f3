"""BagWriter: raw CDR messages into a rosbag2 bag directory, committed every flush interval."""

from __future__ import annotations

import os
import struct
import threading
import time
import weakref
import zlib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Literal, Self, TypeVar

import zstandard
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    Header,
    MessageIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
)

from rotor_rig import __version__
from rotor_rig.bag._layout import (
    MAGIC,
    U64_MAX,
    bag_info,
    dump_yaml,
    record,
    summary_tail,
    write_all,
    write_metadata_yaml,
)
from rotor_rig.bag.types import QosProfile, message_definition
from rotor_rig.errors import BagError

__all__ = ["DEFAULT_QOS", "BagWriter"]

#: keep_last 10, reliable, volatile, infinite durations: what a default rclpy publisher offers.
DEFAULT_QOS = QosProfile()

_MESSAGE_HEADER = struct.Struct("<BQHIQQ")  # opcode, record length, channel, sequence, log time, publish time
_MESSAGE_FIXED = 2 + 4 + 8 + 8
_T = TypeVar("_T")


@dataclass
class _Topic:
    channel_id: int
    topic: str
    msgtype: str
    type_hash: str
    qos: tuple[QosProfile, ...]
    count: int = 0
    sequence: int = 0


@dataclass
class _ClosedChunk:
    """A chunk record and its message indexes waiting in the pending buffer, offsets relative to it."""

    offset: int
    length: int
    index_offsets: dict[int, int]
    index_length: int
    start_ns: int
    end_ns: int
    compressed_size: int
    uncompressed_size: int


@dataclass
class _OpenChunk:
    records: bytearray = field(default_factory=bytearray)
    index: list[tuple[int, int, int]] = field(default_factory=list)  # (channel, log time, offset) per message
    start_ns: int = U64_MAX
    end_ns: int = 0


class BagWriter:
    """Write raw CDR messages into a new rosbag2 bag directory, committed to disk every second.

    Parameters
    ----------
    path : str or os.PathLike
        Bag directory. It is created; it may exist only as an empty directory.
    name : str, optional
        Stem of the MCAP file, ``<name>_0.mcap``; the directory's name by default (as ``ros2 bag record``).
    flush_interval_s : float
        Longest time (s) an accepted message waits in memory before it is committed to the file; see the
        module docstring for what that guarantees.
    chunk_size : int
        Uncompressed chunk size (bytes) at which a chunk is closed; a commit closes the open chunk too.
    compression_level : int
        zstd level of the chunks.
    fsync : bool
        Call ``os.fsync`` at each commit (survives power loss, costs a disk round trip per commit).
    max_interim_index_bytes : int
        Largest chunk-index group (bytes, about 130 per chunk) that every commit rewrites. Beyond it, commits
        before ``close()`` leave the chunk indexes out, so the rewrite stays bounded on long recordings;
        readers then scan the file linearly (rosbags requires log times in order for that) until
        ``close()`` or :func:`recover_bag` writes the full index. The default, 1 MiB, is about two hours
        at one chunk a second.
    max_backwards_s : float, optional
        Reject a log time more than this earlier than the latest one written. ``None`` (default) accepts
        any order, which MCAP permits (readers sort by log time).
    metadata : mapping of str to mapping of str to str, optional
        MCAP metadata records (name -> ``str -> str`` map) written after the header, e.g. the rig's
        ``rotor_rig_config`` (`rotor_rig.bag.rig.machine_record`), indexed in the summary.
    custom_data : mapping of str to str, optional
        rosbag2's ``custom_data`` of ``metadata.yaml`` (version 9).

    Raises
    ------
    BagError
        ``path`` is a file or a non-empty directory, ``flush_interval_s`` / ``chunk_size`` are not > 0, or
        ``metadata`` / ``custom_data`` are not string maps (or a record is named ``rosbag2``, which the
        writer keeps for itself).

    Examples
    --------
    >>> import shutil, tempfile
    >>> from rclpy.serialization import serialize_message
    >>> from std_msgs.msg import String
    >>> tmp = Path(tempfile.mkdtemp())
    >>> with BagWriter(tmp / "bag") as bag:
    ...     cid = bag.add_topic("/chatter", "std_msgs/msg/String")
    ...     bag.write(cid, 1_700_000_000_000_000_000, serialize_message(String(data="hi")))
    >>> bag.message_count, sorted(p.name for p in (tmp / "bag").iterdir())
    (1, ['bag_0.mcap', 'metadata.yaml'])
    >>> shutil.rmtree(tmp)
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        name: str | None = None,
        flush_interval_s: float = 1.0,
        chunk_size: int = 4 * 1024 * 1024,
        compression_level: int = 3,
        fsync: bool = False,
        max_interim_index_bytes: int = 1 << 20,
        max_backwards_s: float | None = None,
        metadata: Mapping[str, Mapping[str, str]] | None = None,
        custom_data: Mapping[str, str] | None = None,
    ) -> None:
        self.path = Path(path)
        records = {name: _string_map(f"metadata[{name!r}]", m) for name, m in _items("metadata", metadata)}
        if "rosbag2" in records or not all(isinstance(n, str) and n for n in records):
            names = sorted(map(repr, records))
            raise BagError(f"metadata names {names}: expected non-empty strings other than 'rosbag2'")
        self.custom_data = _string_map("custom_data", custom_data or {})
        if not flush_interval_s > 0:
            raise BagError(f"flush_interval_s = {flush_interval_s!r}: expected a number > 0 (s)")
        if not chunk_size > 0:
            raise BagError(f"chunk_size = {chunk_size!r}: expected an int > 0 (bytes)")
        if self.path.exists() and not self.path.is_dir():
            raise BagError(f"bag path {str(self.path)!r} exists and is not a directory")
        if self.path.is_dir() and any(self.path.iterdir()):
            raise BagError(f"bag path {str(self.path)!r} exists and is not empty")
        self.path.mkdir(parents=True, exist_ok=True)
        self.mcap_path = self.path / f"{name or self.path.resolve().name}_0.mcap"
        self.flush_interval_s = float(flush_interval_s)
        self.chunk_size = int(chunk_size)
        self._fsync = fsync
        self._max_interim_index_bytes = max_interim_index_bytes
        self._max_backwards_ns = None if max_backwards_s is None else round(max_backwards_s * 1e9)
        self._compressor = zstandard.ZstdCompressor(level=compression_level)

        self._topics: dict[str, _Topic] = {}
        self._by_id: dict[int, _Topic] = {}
        self._schema_ids: dict[str, int] = {}
        self._summary_schemas = bytearray()
        self._summary_channels = bytearray()
        self._summary_chunk_indexes = bytearray()
        self._chunk_count = 0
        self._start_ns = U64_MAX
        self._end_ns = 0
        self._message_count = 0

        self._pending = bytearray()  # whole records not yet in the file, appended at the next commit
        self._pending_chunks: list[_ClosedChunk] = []
        self._chunk = _OpenChunk()
        self._last_commit = time.monotonic()

        # An RLock, so that close() called from a signal handler that interrupted write() does not
        # deadlock; _busy tells it to leave the closing to the interrupted call (see _guarded()).
        self._lock = threading.RLock()
        self._busy = 0
        self._close_requested = False
        self._closed = False
        self._thread_error: BaseException | None = None

        # The thread holds only a weak reference, so a writer dropped without close() can still be finalised.
        self._stop = threading.Event()
        self._thread = threading.Thread(
            target=_flush_loop, args=(weakref.ref(self), self._stop), name="BagWriter-flush", daemon=True
        )
        self._file = open(self.mcap_path, "xb", buffering=0)  # noqa: SIM115 - closed by close()
        header = MAGIC + record(Header(profile="ros2", library=f"rotor_rig {__version__}"))
        # The metadata records sit in the data section, before any message, and so survive every commit.
        self._metadata_indexes = bytearray()
        for name, values in records.items():
            rec = record(Metadata(name=name, metadata=values))
            self._metadata_indexes += record(MetadataIndex(offset=len(header), length=len(rec), name=name))
            header += rec
        self._metadata_count = 1 + len(records)
        write_all(self._file, header)
        self._data_end = len(header)
        self._commit()
        self._thread.start()

    # ------------------------------------------------------------------ public API

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has run."""
        return self._closed

    @property
    def message_count(self) -> int:
        """Messages accepted so far."""
        return self._message_count

    def add_topic(
        self, topic: str, msgtype: str, qos: QosProfile | Iterable[QosProfile] = DEFAULT_QOS, *,
        commit: bool = True,
    ) -> int:
        """Declare a topic and commit, so the file and ``metadata.yaml`` list it at once.

        Parameters
        ----------
        topic : str
            Topic name, e.g. ``"/rig/probes"``.
        msgtype : str
            ``pkg/msg/Type`` (``pkg/Type`` is accepted and stored canonically).
        qos : QosProfile or iterable of QosProfile
            The offered QoS profile(s) (one per publisher, as rosbag2 records them).
        commit : bool
            False: listed from the next commit on (declaring many topics at once, then `flush`; each
            commit rewrites the summary and ``metadata.yaml``).

        Returns
        -------
        int
            The channel id, to pass to :meth:`write` instead of the topic name.

        Raises
        ------
        BagError
            The topic exists already, the type is unknown, or the writer is closed.
        """
        qos_list = [qos] if isinstance(qos, QosProfile) else list(qos)
        return self._guarded("add_topic", self._add_topic, topic, msgtype, tuple(qos_list), commit)

    def write(
        self,
        topic: str | int,
        log_time_ns: int,
        data: bytes | bytearray | memoryview,
        publish_time_ns: int | None = None,
    ) -> None:
        """Append one serialised message.

        Parameters
        ----------
        topic : str or int
            Topic name or the channel id :meth:`add_topic` returned.
        log_time_ns : int
            Log time (ns since the Unix epoch, or the rig's clock: the rig's recorder gives the message's
            own stamp, `rotor_rig.bag.rig.head_stamp_ns`); any order is accepted unless
            ``max_backwards_s`` was given.
        data : bytes-like
            The CDR message as received, stored as is.
        publish_time_ns : int, optional
            Publish time (ns); ``log_time_ns`` by default.

        Raises
        ------
        BagError
            Unknown topic, a time outside [0, 2**64), a log time too far back, or the writer is closed.
        """
        self._guarded("write", self._write, topic, log_time_ns, data, publish_time_ns)

    def flush(self) -> None:
        """Commit now: everything written so far is in the file (and ``metadata.yaml``) when this returns."""
        self._guarded("flush", self._commit)

    def close(self) -> None:
        """Commit and close; the bag is complete. A second call does nothing.

        Called from a signal handler that interrupted :meth:`write` (or another method) of this writer, it
        only marks the writer for closing; the interrupted call closes it before it returns. Interrupted
        itself, it leaves the writer open, and the next call commits again.
        """
        with self._lock:
            if self._closed:
                return
            if self._busy:
                self._close_requested = True
                return
            self._busy += 1
            try:
                self._close_locked()
            finally:
                self._busy -= 1
        # Not while holding the lock: the thread may be waiting for it.
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join()

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> Literal[False]:
        # Close on an exception too: the messages written so far are good, and a closed bag is complete.
        self.close()
        return False

    # ------------------------------------------------------------------ internals
    #
    # Ctrl-C may land anywhere. CPython runs a Python signal handler (KeyboardInterrupt) only at a function
    # call, a function's start or a backward jump, so each state change below is a run of statements with no
    # call among them: a message, a closed chunk or a commit is either wholly in the writer's state or not
    # at all, and close() run after the interrupt finds a consistent writer. The lock is only ever taken by
    # ``with``, which an interrupt cannot leave held.

    def _guarded(self, what: str, method: Callable[..., _T], *args: object) -> _T:
        """Run ``method(*args)`` under the lock as the public call ``what``; a close() requested meanwhile
        (by a signal handler that interrupted it) runs as it returns."""
        with self._lock:
            self._busy += 1
            try:
                self._check_usable(what)
                return method(*args)
            finally:
                try:
                    if self._close_requested and self._busy == 1 and not self._closed:
                        self._close_locked()  # still busy: a handler's close() meanwhile only asks again
                finally:
                    self._busy -= 1

    def _check_usable(self, what: str) -> None:
        if self._closed or self._close_requested:
            raise BagError(f"{what}() on a closed bag {str(self.path)!r}")
        if self._thread_error is not None:
            raise BagError(
                f"the bag's background commit failed: {self._thread_error}"
            ) from self._thread_error

    def _close_locked(self) -> None:
        self._stop.set()
        try:
            self._commit(final=True)
        except KeyboardInterrupt:
            raise  # left open: the next close() (the with block's, or the finaliser's) commits again
        except BaseException:
            self._closed = True
            self._file.close()
            raise
        self._closed = True
        self._file.close()

    def _add_topic(self, topic: str, msgtype: str, qos: tuple[QosProfile, ...], commit: bool) -> int:
        if topic in self._topics:
            raise BagError(f"topic {topic!r} is already in the bag (as {self._topics[topic].msgtype})")
        definition = message_definition(msgtype)
        schema_id = self._schema_ids.get(definition.msgtype)
        schema = b""
        if schema_id is None:
            schema_id = len(self._schema_ids) + 1
            schema = record(
                Schema(
                    id=schema_id, name=definition.msgtype, encoding="ros2msg", data=definition.text.encode()
                )
            )
        channel_id = len(self._topics) + 1
        channel = record(
            Channel(
                id=channel_id,
                topic=topic,
                message_encoding="cdr",
                schema_id=schema_id,
                metadata={
                    "offered_qos_profiles": dump_yaml([q.to_dict() for q in qos]),
                    "topic_type_hash": definition.type_hash,
                },
            )
        )
        entry = _Topic(channel_id, topic, definition.msgtype, definition.type_hash, qos)
        added = schema + channel
        # No call from here to the commit (see above).
        if schema:
            self._schema_ids[definition.msgtype] = schema_id
            self._summary_schemas += schema
        self._pending += added
        self._summary_channels += channel
        self._topics[topic] = entry
        self._by_id[channel_id] = entry
        if commit:
            self._commit()
        return channel_id

    def _write(
        self,
        topic: str | int,
        log_time_ns: int,
        data: bytes | bytearray | memoryview,
        publish_time_ns: int | None,
    ) -> None:
        entry = self._by_id.get(topic) if isinstance(topic, int) else self._topics.get(topic)
        if entry is None:
            known = ", ".join(repr(t) for t in self._topics) or "none"
            raise BagError(f"unknown topic {topic!r}: add it with add_topic() first (known: {known})")
        publish = log_time_ns if publish_time_ns is None else publish_time_ns
        if not (0 <= log_time_ns <= U64_MAX and 0 <= publish <= U64_MAX):
            raise BagError(
                f"{entry.topic}: times must be ints in [0, 2**64) ns, got {log_time_ns}, {publish}"
            )
        if (
            self._max_backwards_ns is not None
            and self._message_count
            and log_time_ns < self._end_ns - self._max_backwards_ns
        ):
            raise BagError(
                f"{entry.topic}: log time {log_time_ns} ns is {(self._end_ns - log_time_ns) / 1e9:.3f} s"
                f" before the latest ({self._end_ns} ns); max_backwards_s allows "
                f"{self._max_backwards_ns / 1e9:g} s"
            )
        chunk = self._chunk
        try:
            header = _MESSAGE_HEADER.pack(
                Opcode.MESSAGE,
                _MESSAGE_FIXED + len(data),
                entry.channel_id,
                entry.sequence,
                log_time_ns,
                publish,
            )
        except struct.error:  # a float or other non-integer time
            raise BagError(
                f"{entry.topic}: times must be ints (ns), got {log_time_ns!r}, {publish!r}"
            ) from None
        message = header + data
        offset = len(chunk.records)
        # No call from here to the size check (see above).
        chunk.records += message
        chunk.index += ((entry.channel_id, log_time_ns, offset),)
        entry.sequence = (entry.sequence + 1) & 0xFFFFFFFF
        entry.count += 1
        self._message_count += 1
        if log_time_ns < chunk.start_ns:
            chunk.start_ns = log_time_ns
        if log_time_ns > chunk.end_ns:
            chunk.end_ns = log_time_ns
        if log_time_ns < self._start_ns:
            self._start_ns = log_time_ns
        if log_time_ns > self._end_ns:
            self._end_ns = log_time_ns
        if len(chunk.records) >= self.chunk_size:
            self._close_chunk()
        if time.monotonic() - self._last_commit >= self.flush_interval_s:
            self._commit()

    def _commit_if_due(self) -> bool:
        """Commit from the background thread when messages have waited flush_interval_s; False to stop."""
        with self._lock:
            if self._closed:
                return False
            due = time.monotonic() - self._last_commit >= self.flush_interval_s
            if not self._busy and due and (self._chunk.records or self._pending):
                try:
                    self._commit()
                except Exception as err:  # reported by the next write(): the thread must not fail silently
                    self._thread_error = err
                    return False
            return True

    def _close_chunk(self) -> None:
        chunk = self._chunk
        if not chunk.records:
            return
        raw = bytes(chunk.records)
        compressed = self._compressor.compress(raw)
        chunk_record = record(
            Chunk(
                compression="zstd",
                data=compressed,
                message_start_time=chunk.start_ns,
                message_end_time=chunk.end_ns,
                uncompressed_crc=zlib.crc32(raw),
                uncompressed_size=len(raw),
            )
        )
        offset = len(self._pending)
        indexes = bytearray()
        index_offsets = {}
        by_channel: dict[int, list[tuple[int, int]]] = {}
        for channel_id, log_time_ns, at in chunk.index:
            by_channel.setdefault(channel_id, []).append((log_time_ns, at))
        for channel_id in sorted(by_channel):
            index_offsets[channel_id] = offset + len(chunk_record) + len(indexes)
            # Out-of-order log times are allowed; the index lists them sorted by time.
            indexes += record(MessageIndex(channel_id=channel_id, records=sorted(by_channel[channel_id])))
        closed = _ClosedChunk(
            offset,
            len(chunk_record),
            index_offsets,
            len(indexes),
            chunk.start_ns,
            chunk.end_ns,
            len(compressed),
            len(raw),
        )
        added, fresh = chunk_record + indexes, _OpenChunk()
        # No call from here on (see above): an interrupt before leaves the chunk open and intact.
        self._pending += added
        self._pending_chunks += (closed,)
        self._chunk = fresh

    def _commit(self, *, final: bool = False) -> None:
        """Append the pending records and a fresh summary, then replace metadata.yaml (module docstring)."""
        self._close_chunk()
        base = self._data_end
        # Built aside and stored only once the file is written, so a commit interrupted (KeyboardInterrupt)
        # and run again by close() writes the same bytes instead of indexing the chunks twice.
        chunk_indexes = bytearray(self._summary_chunk_indexes)
        for closed in self._pending_chunks:
            chunk_indexes += record(
                ChunkIndex(
                    message_start_time=closed.start_ns,
                    message_end_time=closed.end_ns,
                    chunk_start_offset=base + closed.offset,
                    chunk_length=closed.length,
                    message_index_offsets={k: base + v for k, v in closed.index_offsets.items()},
                    message_index_length=closed.index_length,
                    compression="zstd",
                    compressed_size=closed.compressed_size,
                    uncompressed_size=closed.uncompressed_size,
                )
            )
        chunk_count = self._chunk_count + len(self._pending_chunks)
        data_end = base + len(self._pending)
        info = self.bag_info()
        tail = summary_tail(
            data_end,
            schemas=bytes(self._summary_schemas),
            channels=bytes(self._summary_channels),
            chunk_indexes=bytes(chunk_indexes)
            if final or len(chunk_indexes) <= self._max_interim_index_bytes
            else b"",
            statistics=Statistics(
                message_count=self._message_count,
                schema_count=len(self._schema_ids),
                channel_count=len(self._topics),
                attachment_count=0,
                metadata_count=self._metadata_count,
                chunk_count=chunk_count,
                message_start_time=self._start_ns if self._message_count else 0,
                message_end_time=self._end_ns,
                channel_message_counts={t.channel_id: t.count for t in self._by_id.values() if t.count},
            ),
            serialized_metadata=dump_yaml(info),
            metadata_indexes=bytes(self._metadata_indexes),
        )
        # Truncate first: a write cut short then leaves a file without a footer (which recover_bag repairs),
        # never a stale footer pointing into new data.
        self._file.truncate(base)
        self._file.seek(base)
        write_all(self._file, self._pending)  # two writes rather than one concatenated copy of ~1 s of data
        write_all(self._file, tail)
        if self._fsync:
            os.fsync(self._file.fileno())
        empty = bytearray()
        # One call-free assignment (see above): the file holds what the state says, or the commit runs again.
        (
            self._summary_chunk_indexes,
            self._chunk_count,
            self._data_end,
            self._pending,
            self._pending_chunks,
        ) = chunk_indexes, chunk_count, data_end, empty, []
        write_metadata_yaml(self.path, info, fsync=self._fsync)
        self._last_commit = time.monotonic()

    def bag_info(self) -> dict[str, object]:
        topics = [
            {
                "topic_metadata": {
                    "name": t.topic,
                    "type": t.msgtype,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": [q.to_dict() for q in t.qos],
                    "type_description_hash": t.type_hash,
                },
                "message_count": t.count,
            }
            for t in self._by_id.values()
        ]
        return bag_info(
            self.mcap_path.name, topics, self._start_ns, self._end_ns, self._message_count, self.custom_data
        )

    def __del__(self) -> None:
        # A writer dropped without close() (no `with`) still leaves a complete bag.
        if not getattr(self, "_closed", True) and hasattr(self, "_file") and not self._file.closed:
            try:
                self.close()
            except Exception:  # noqa: S110 - nothing sensible to do in a finaliser
                pass


def _items(what: str, m: object) -> list[tuple[object, object]]:
    if m is None:
        return []
    if not isinstance(m, Mapping):
        raise BagError(f"{what} = {m!r}: expected a mapping")
    return list(m.items())


def _string_map(what: str, m: object) -> dict[str, str]:
    """``m`` as a dict of str to str (BagError otherwise): what MCAP metadata and custom_data hold."""
    items = _items(what, m)
    bad = [k for k, v in items if not isinstance(k, str) or not isinstance(v, str)]
    if bad:
        raise BagError(f"{what}: keys and values must be strings (not at {bad[:3]!r})")
    return dict(items)  # type: ignore[arg-type]


def _flush_loop(ref: weakref.ReferenceType[BagWriter], stop: threading.Event) -> None:
    """Background commits, so a message waits at most about flush_interval_s even when writes stop."""
    writer = ref()
    if writer is None:
        return
    period = writer.flush_interval_s / 4
    del writer
    while not stop.wait(period):
        writer = ref()
        if writer is None or not writer._commit_if_due():
            return
        del writer
