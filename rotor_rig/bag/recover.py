"""recover_bag: make a bag readable again after its writer died mid-write."""

from __future__ import annotations

import os
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

import yaml
import zstandard
from mcap.data_stream import ReadDataStream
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
from rotor_rig.errors import BagError

__all__ = ["recover_bag"]


def recover_bag(path: str | os.PathLike[str]) -> int:
    """Make a bag readable after its writer died, keeping every record written whole.

    The MCAP file is scanned from its header; the data section ends at the first record that is cut short,
    unknown, a DataEnd, or a chunk whose contents fail to decompress or check. The file is truncated there
    (dropping a summary that may be stale), message indexes are rebuilt for a chunk whose indexes were cut
    off, and a new summary, footer and ``metadata.yaml`` are written. Running it on a complete bag rewrites
    the same summary.

    Parameters
    ----------
    path : str or os.PathLike
        Bag directory (holding one ``*_0.mcap``) or the ``.mcap`` file itself.

    Returns
    -------
    int
        Number of messages in the recovered bag.

    Raises
    ------
    BagError
        No MCAP file, or the file does not start with an MCAP header of profile ``ros2``.
    """
    path = Path(path)
    if path.is_dir():
        candidates = sorted(path.glob("*.mcap"))
        if len(candidates) != 1:
            raise BagError(
                f"bag {str(path)!r}: expected one .mcap file, found {[c.name for c in candidates]}"
            )
        mcap_path, bag_dir = candidates[0], path
    else:
        mcap_path, bag_dir = path, path.parent
    custom_data = _custom_data(bag_dir / "metadata.yaml")
    with open(mcap_path, "r+b") as f:
        scan = _scan(f, mcap_path)
        f.truncate(scan.data_end)
        f.seek(scan.data_end)
        write_all(f, scan.rebuilt_indexes)
        data_end = scan.data_end + len(scan.rebuilt_indexes)

        counts: dict[int, int] = {}
        start_ns, end_ns, total = U64_MAX, 0, 0
        for chunk in scan.chunks:
            for cid, n in chunk.counts.items():
                counts[cid] = counts.get(cid, 0) + n
            if chunk.counts:
                start_ns = min(start_ns, chunk.index.message_start_time)
                end_ns = max(end_ns, chunk.index.message_end_time)
            total += sum(chunk.counts.values())

        topics = []
        for cid, channel in scan.channels.items():
            schema = scan.schemas.get(channel.schema_id)
            qos = yaml.safe_load(channel.metadata.get("offered_qos_profiles", "") or "[]") or []
            topics.append(
                {
                    "topic_metadata": {
                        "name": channel.topic,
                        "type": schema.name if schema else "",
                        "serialization_format": channel.message_encoding,
                        "offered_qos_profiles": qos,
                        "type_description_hash": channel.metadata.get("topic_type_hash", ""),
                    },
                    "message_count": counts.get(cid, 0),
                }
            )
        info = bag_info(mcap_path.name, topics, start_ns, end_ns, total, custom_data)
        tail = summary_tail(
            data_end,
            schemas=b"".join(record(s) for s in scan.schemas.values()),
            channels=b"".join(record(c) for c in scan.channels.values()),
            chunk_indexes=b"".join(record(c.index) for c in scan.chunks),
            statistics=Statistics(
                message_count=total,
                schema_count=len(scan.schemas),
                channel_count=len(scan.channels),
                attachment_count=0,
                metadata_count=1 + len(scan.metadata),
                chunk_count=len(scan.chunks),
                message_start_time=start_ns if total else 0,
                message_end_time=end_ns,
                channel_message_counts={k: v for k, v in counts.items() if v},
            ),
            serialized_metadata=dump_yaml(info),
            metadata_indexes=b"".join(record(m) for m in scan.metadata),
        )
        write_all(f, tail)
    write_metadata_yaml(bag_dir, info)
    return total


def _custom_data(meta: Path) -> dict[str, str] | None:
    """The custom_data of the metadata.yaml being replaced (the machine record), if readable."""
    try:
        info = yaml.safe_load(meta.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
        custom = info.get("custom_data") or None
        return {str(k): str(v) for k, v in custom.items()} if custom else None
    except (OSError, KeyError, TypeError, AttributeError, yaml.YAMLError):
        return None


@dataclass
class _ScannedChunk:
    index: ChunkIndex
    counts: dict[int, int]


@dataclass
class _Scan:
    data_end: int
    schemas: dict[int, Schema]
    channels: dict[int, Channel]
    chunks: list[_ScannedChunk]
    rebuilt_indexes: bytes
    metadata: list[MetadataIndex] = field(default_factory=list)  # records other than the closing rosbag2


@dataclass
class _ChunkInProgress:
    """A whole chunk record found by the scan, with the message indexes found after it so far."""

    offset: int
    length: int
    chunk: Chunk
    counts: dict[int, int]
    entries: dict[int, list[tuple[int, int]]]
    index_offsets: dict[int, int] = field(default_factory=dict)
    index_end: int = 0

    def settle(self) -> tuple[_ScannedChunk, bytes]:
        """The chunk's index, and the message indexes to write after it when its own were cut off."""
        chunk_end = self.offset + self.length
        offsets, index_end, rebuilt = self.index_offsets, self.index_end or chunk_end, bytearray()
        if set(offsets) != set(self.entries):
            offsets = {}
            for cid in sorted(self.entries):
                offsets[cid] = chunk_end + len(rebuilt)
                rebuilt += record(MessageIndex(channel_id=cid, records=sorted(self.entries[cid])))
            index_end = chunk_end + len(rebuilt)
        index = ChunkIndex(
            message_start_time=self.chunk.message_start_time,
            message_end_time=self.chunk.message_end_time,
            chunk_start_offset=self.offset,
            chunk_length=self.length,
            message_index_offsets=offsets,
            message_index_length=index_end - chunk_end,
            compression=self.chunk.compression,
            compressed_size=len(self.chunk.data),
            uncompressed_size=self.chunk.uncompressed_size,
        )
        return _ScannedChunk(index, self.counts), bytes(rebuilt)


def _scan(f: BinaryIO, name: Path) -> _Scan:
    """Walk the data section of an MCAP file and keep the records that are whole (see recover_bag).

    Kept: Schema, Channel, Chunk (when it decompresses and its CRC matches), the Message Index records
    after a chunk, and Metadata records other than ``rosbag2`` (the writer's own, after the header). The
    scan stops at the first record cut short, at DataEnd or the ``rosbag2`` Metadata record (the writer
    puts it only in front of DataEnd), or at anything else the writer never writes.
    """
    data = memoryview(f.read())
    size = len(data)
    if size < 17 or bytes(data[:8]) != MAGIC or data[8] != Opcode.HEADER:
        raise BagError(f"{str(name)!r} is not an MCAP file (bad magic or header)")
    (length,) = struct.unpack_from("<Q", data, 9)
    header = Header.read(ReadDataStream(_Bytes(data[17 : 17 + length])))
    if header.profile != "ros2":
        raise BagError(f"{str(name)!r}: MCAP profile {header.profile!r}, expected 'ros2'")
    pos = good_end = 17 + length
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    chunks: list[_ScannedChunk] = []
    metadata: list[MetadataIndex] = []
    current: _ChunkInProgress | None = None
    while pos + 9 <= size:
        opcode = data[pos]
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        end = pos + 9 + length
        if end > size:
            break
        if opcode == Opcode.MESSAGE_INDEX and current is not None and length >= 6:
            current.index_offsets[struct.unpack_from("<H", data, pos + 9)[0]] = pos
            current.index_end = end
            pos = end
            continue
        if current is not None:
            scanned, rebuilt = current.settle()
            chunks.append(scanned)
            if rebuilt:  # rebuilt indexes must sit right after their chunk; nothing later can be kept
                return _Scan(current.offset + current.length, schemas, channels, chunks, rebuilt, metadata)
            good_end, current = scanned.index.chunk_start_offset + scanned.index.chunk_length, None
            good_end += scanned.index.message_index_length
        body = ReadDataStream(_Bytes(data[pos + 9 : end]))
        try:
            if opcode == Opcode.SCHEMA:
                schema = Schema.read(body)
                schemas[schema.id] = schema
            elif opcode == Opcode.CHANNEL:
                channel = Channel.read(body)
                channels[channel.id] = channel
            elif opcode == Opcode.METADATA:
                meta = Metadata.read(body)
                if meta.name == "rosbag2":
                    break
                metadata.append(MetadataIndex(offset=pos, length=end - pos, name=meta.name))
            elif opcode == Opcode.CHUNK:
                chunk = Chunk.read(body)
                counts, entries = _chunk_messages(chunk)
                current = _ChunkInProgress(pos, end - pos, chunk, counts, entries)
            else:
                break
        except Exception:  # noqa: BLE001 - any record that does not decode marks where the good data ends
            break
        if current is None:
            good_end = end
        pos = end
    rebuilt = b""
    if current is not None:
        scanned, rebuilt = current.settle()
        chunks.append(scanned)
        good_end = current.offset + current.length + (0 if rebuilt else scanned.index.message_index_length)
    return _Scan(good_end, schemas, channels, chunks, rebuilt, metadata)


class _Bytes:
    """A minimal readable stream over a memoryview, for mcap's record readers."""

    def __init__(self, view: memoryview) -> None:
        self._view = view
        self._pos = 0

    def read(self, n: int = -1) -> bytes:
        end = len(self._view) if n < 0 else min(len(self._view), self._pos + n)
        out = bytes(self._view[self._pos : end])
        self._pos = end
        return out


def _chunk_messages(chunk: Chunk) -> tuple[dict[int, int], dict[int, list[tuple[int, int]]]]:
    """Per-channel message counts and (log time, offset) index entries of a chunk, checking its contents."""
    if chunk.compression == "zstd":
        raw = zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=chunk.uncompressed_size)
    elif chunk.compression == "":
        raw = chunk.data
    else:
        raise BagError(f"chunk compression {chunk.compression!r}: recover_bag reads only zstd or none")
    if len(raw) != chunk.uncompressed_size or (
        chunk.uncompressed_crc and zlib.crc32(raw) != chunk.uncompressed_crc
    ):
        raise BagError("chunk contents do not match their size or CRC")
    counts: dict[int, int] = {}
    entries: dict[int, list[tuple[int, int]]] = {}
    pos = 0
    while pos < len(raw):
        opcode = raw[pos]
        (length,) = struct.unpack_from("<Q", raw, pos + 1)
        if opcode == Opcode.MESSAGE:
            cid, _, log_time = struct.unpack_from("<HIQ", raw, pos + 9)
            counts[cid] = counts.get(cid, 0) + 1
            entries.setdefault(cid, []).append((log_time, pos))
        pos += 9 + length
    if pos != len(raw):
        raise BagError("chunk records overrun the chunk")
    return counts, entries
