"""Rig messages to `rotor_rig.view.RigViewLogger` inputs: a streaming pass over a rig bag, and the live
message handlers the viewer node shares with it.

`stream_rig_bag` reads a recorder's bag directory message by message (``mcap`` reader in log-time order,
rclpy's CDR deserializer), never holding more than one message: a 10-minute recording (about 1 GB of probe
blocks) converts in constant memory, where `nodes.bag_io.read_rig_bag` keeps every block.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

from nodes import convert, topics
from nodes.bag_io import rig_bag_files
from rotor_rig.errors import RotorRigError
from rotor_rig.view import RigViewLogger

__all__ = ["FED_TOPICS", "bag_span_s", "feed", "stream_rig_bag"]

FED_TOPICS = (topics.PROBES, topics.KEYPHASOR, topics.SPEED, topics.STATS, topics.EVENTS)


def feed(logger: RigViewLogger, topic: str, msg: Any) -> None:
    """Hand one deserialized rig message to the logger."""
    if topic == topics.PROBES.name:
        logger.feed_block(convert.probe_block_from_msg(msg))
    elif topic == topics.KEYPHASOR.name:
        logger.feed_keyphasor(convert.keyphasor_from_msg(msg))
    elif topic == topics.SPEED.name:
        logger.feed_speed(convert.stamp_s(msg.header.stamp), float(msg.speed_rpm))
    elif topic == topics.STATS.name:
        logger.feed_stats(float(msg.sim_time_s), float(msg.real_time_factor),
                          float(msg.target_real_time_factor))
    elif topic == topics.EVENTS.name:
        logger.feed_event(convert.event_from_msg(msg), bool(msg.active))


def bag_span_s(bag_dir: str | Path) -> float | None:
    """Log-time span of the bag (s) from the MCAP summaries, None when a file has none (a recording cut
    short before its index was written)."""
    from mcap.reader import make_reader

    lo, hi = None, None
    for path in rig_bag_files(bag_dir):
        try:
            with path.open("rb") as f:
                summary = make_reader(f).get_summary()
        except Exception:  # a truncated file: no summary
            return None
        if summary is None or summary.statistics is None:
            return None
        st = summary.statistics
        lo = st.message_start_time if lo is None else min(lo, st.message_start_time)
        hi = st.message_end_time if hi is None else max(hi, st.message_end_time)
    return None if lo is None else (hi - lo) / 1e9


def stream_rig_bag(bag_dir: str | Path, wanted=FED_TOPICS) -> Iterator[tuple[str, Any]]:
    """(topic, deserialized message) for the bag's messages on ``wanted`` topics, in log-time order.

    Raises
    ------
    RotorRigError
        No such directory, no MCAP file, or a file that does not read as MCAP (one line, with the file).
    """
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message

    types = {t.name: t.msgtype for t in wanted}
    for path in rig_bag_files(bag_dir):
        try:
            with path.open("rb") as f:
                for _schema, channel, message in make_reader(f).iter_messages(topics=list(types),
                                                                              log_time_order=True):
                    yield channel.topic, deserialize_message(message.data, types[channel.topic])
        except RotorRigError:
            raise
        except Exception as e:  # a truncated or corrupt file: McapError, struct.error, EOFError, ...
            why = " ".join(str(e).split()) or type(e).__name__
            raise RotorRigError(f"cannot read {path}: {why}") from None
