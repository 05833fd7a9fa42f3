"""MCAP and metadata.yaml pieces shared by the writer and recover_bag: records, summary, bag info."""

from __future__ import annotations

import os
import struct
import zlib
from pathlib import Path

import yaml
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import DataEnd, Footer, McapRecord, Metadata, MetadataIndex, Statistics, SummaryOffset

MAGIC = b"\x89MCAP0\r\n"
U64_MAX = 2**64 - 1


# libyaml's emitter where PyYAML was built with it: the same text as the pure-Python one, about 4x faster (a
# bag rewrites its metadata.yaml at every commit: 9 ms of Python each time).
_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def dump_yaml(obj: object) -> str:
    """YAML in the block style and key order rosbag2 writes."""
    return yaml.dump(obj, Dumper=_DUMPER, sort_keys=False, default_flow_style=False)


def record(rec: McapRecord) -> bytes:
    """One MCAP record, serialised."""
    builder = RecordBuilder()
    rec.write(builder)
    return builder.end()


def write_all(f: object, data: bytes | bytearray) -> None:
    view = memoryview(data)
    while view:
        n = f.write(view)  # type: ignore[attr-defined]  # a raw FileIO may write less than asked
        view = view[n:]


def bag_info(
    file_name: str,
    topics: list[dict[str, object]],
    start_ns: int,
    end_ns: int,
    count: int,
    custom_data: dict[str, str] | None = None,
) -> dict[str, object]:
    """The ``rosbag2_bagfile_information`` mapping of metadata.yaml version 9, keys in Jazzy's order."""
    start = start_ns if count else 0
    duration = end_ns - start_ns if count else 0
    return {
        "version": 9,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": topics,
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [
            {
                "path": file_name,
                "starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": duration},
                "message_count": count,
            }
        ],
        "custom_data": dict(custom_data) if custom_data else None,
        "ros_distro": "jazzy",
    }


def write_metadata_yaml(bag_dir: Path, info: dict[str, object], *, fsync: bool = False) -> None:
    tmp = bag_dir / "metadata.yaml.tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(dump_yaml({"rosbag2_bagfile_information": info}))
        if fsync:
            f.flush()
            os.fsync(f.fileno())
    os.replace(tmp, bag_dir / "metadata.yaml")


def summary_tail(
    data_end: int,
    *,
    schemas: bytes,
    channels: bytes,
    chunk_indexes: bytes,
    statistics: Statistics,
    serialized_metadata: str,
    metadata_indexes: bytes = b"",
) -> bytes:
    """Bytes from the end of the data section to the end of the file: metadata, DataEnd, summary, footer.

    ``metadata_indexes`` are the MetadataIndex records of metadata records earlier in the data section.
    """
    metadata = record(Metadata(name="rosbag2", metadata={"serialized_metadata": serialized_metadata}))
    # The data-section CRC is optional (0 = not computed); computing it would mean hashing every byte twice.
    data_end_record = record(DataEnd(data_section_crc=0))
    summary_start = data_end + len(metadata) + len(data_end_record)
    groups = [
        (Opcode.SCHEMA, schemas),
        (Opcode.CHANNEL, channels),
        (Opcode.CHUNK_INDEX, chunk_indexes),
        (
            Opcode.METADATA_INDEX,
            metadata_indexes + record(MetadataIndex(offset=data_end, length=len(metadata), name="rosbag2")),
        ),
        (Opcode.STATISTICS, record(statistics)),
    ]
    summary = bytearray()
    offsets = bytearray()
    for opcode, body in groups:
        if body:
            offsets += record(
                SummaryOffset(
                    group_opcode=opcode, group_start=summary_start + len(summary), group_length=len(body)
                )
            )
            summary += body
    summary_offset_start = summary_start + len(summary)
    footer_head = struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, summary_offset_start)
    crc = zlib.crc32(footer_head, zlib.crc32(offsets, zlib.crc32(summary)))
    footer = record(
        Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=crc)
    )
    return metadata + data_end_record + bytes(summary) + bytes(offsets) + footer + MAGIC
