"""One rig message, as a library object, handed to a `RigViewLogger`: the feed that the live viewer node
(after ``nodes/convert.py``) and ``rotor-rig view`` (after `rotor_rig.recording.stream_recording`) share."""

from __future__ import annotations

from typing import Any

from rotor_rig.recording import topics

from .logger import RigViewLogger

__all__ = ["FED_TOPICS", "feed"]

#: The topics the view shows, in the order the viewer node subscribes to them.
FED_TOPICS = (topics.PROBES, topics.KEYPHASOR, topics.SPEED, topics.STATS, topics.EVENTS)


def feed(logger: RigViewLogger, topic: str, item: Any) -> None:
    """Hand one message's library object to the logger: a `ProbeBlock` (/rig/probes), a keyphasor instant
    in s (/rig/keyphasor), a `rotor_rig.recording.SpeedReading` (/rig/speed), a `rotor_rig.rig.RigStats`
    (/rig/stats) or a `rotor_rig.recording.EventMessage` (/rig/diagnostics/events); other topics are
    ignored."""
    if topic == topics.PROBES:
        logger.feed_block(item)
    elif topic == topics.KEYPHASOR:
        logger.feed_keyphasor(item)
    elif topic == topics.SPEED:
        logger.feed_speed(item.t_s, item.speed_rpm)
    elif topic == topics.STATS:
        logger.feed_stats(item.sim_t_s, item.real_time_factor, item.target_real_time_factor)
    elif topic == topics.EVENTS:
        logger.feed_event(item.event, item.active)
