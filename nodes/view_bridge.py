"""Rig messages to `rotor_rig.view.RigViewLogger` inputs: a streaming pass over a rig bag, and the live
message handlers the viewer node shares with it.

`stream_rig_bag` reads a recording (run directory, bag directory or ``.mcap``) message by message
(`rotor_rig.bag.reader.BagStream` in log-time order, CRCs checked, rclpy's CDR deserializer), holding no more
than its reordering window: a 10-minute recording (about 1 GB of probe blocks) converts in constant memory,
where `nodes.bag_io.read_rig_bag` keeps every block.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

from nodes import convert, topics
from nodes.bag_io import rig_bag_files
from rotor_rig.bag.reader import BagStream, resolve_bag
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
        No such recording, no MCAP file, or a file cut short or damaged (one line: the file and where),
        after the messages before the damage.
    """
    from rclpy.serialization import deserialize_message

    types = {t.name: t for t in wanted}
    stream = BagStream(resolve_bag(bag_dir), topics=list(types))
    for m in stream:
        t = types[m.topic.name]
        if m.topic.type_name != t.type_name:
            continue  # a foreign type on one of the rig's topic names
        try:
            msg = deserialize_message(m.data, t.msgtype)
        except Exception as e:  # noqa: BLE001 - bytes that do not decode as the type
            why = " ".join(str(e).split()) or type(e).__name__
            raise RotorRigError(f"cannot decode a {t.name} message at log time {m.log_time_ns} ns: "
                                f"{why}") from None
        yield t.name, msg
    if stream.error:
        raise RotorRigError(stream.error)
