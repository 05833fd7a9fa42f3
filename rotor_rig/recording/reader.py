"""The one reader of rig bags: `read_recording` (the whole recording, in one pass) and `stream_recording`
(message by message, in constant memory).

A recording is a run directory, a bag directory or an ``.mcap`` file (`rotor_rig.bag.reader.resolve_bag`).
Messages come from `rotor_rig.bag.reader.BagStream` (log-time order, CRCs checked: a cut or damaged file is
one error line saying where) and are decoded by `rotor_rig.bag.cdr` from the schemas the bag itself holds,
so nothing of ROS is needed to read one.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rotor_rig.bag.cdr import CdrDecoder, CdrError
from rotor_rig.bag.reader import BagStream, BagTopic, bag_time_range, resolve_bag
from rotor_rig.bag.types import message_definition
from rotor_rig.diagnostics import Event
from rotor_rig.errors import BagError, RotorRigError
from rotor_rig.faults import FaultSchedule
from rotor_rig.probes import ProbeBlock
from rotor_rig.rig.stats import RigStats

from . import decode, topics

__all__ = ["STREAMED_TOPICS", "RigRecording", "read_recording", "recorded_events", "recording_span_s",
           "schedule_in_force", "stream_recording"]

#: What `stream_recording` yields by default: the topics the Rerun view shows.
STREAMED_TOPICS = (topics.PROBES, topics.KEYPHASOR, topics.SPEED, topics.STATS, topics.EVENTS)

# Topic -> decoded message to library object.
_TO_LIBRARY: dict[str, Callable[[dict[str, Any]], Any]] = {
    topics.PROBES: decode.probe_block,
    topics.KEYPHASOR: decode.keyphasor_s,
    topics.SPEED: decode.speed_reading,
    topics.GROUND_TRUTH: decode.truth_reading,
    topics.STATS: decode.stats,
    topics.EVENTS: decode.event_message,
    topics.FAULT_SCHEDULE: decode.fault_schedule,
}


@dataclass
class RigRecording:
    """What a rig bag holds, as arrays and library objects.

    Attributes
    ----------
    bag_dir : Path
        The bag directory (or ``.mcap`` file) read.
    blocks : list of rotor_rig.probes.ProbeBlock
        Every /rig/probes block, in ``first_sample_index`` order.
    keyphasor_s : numpy.ndarray
        The /rig/keyphasor instants (s), increasing.
    speed_t_s, speed_rpm : numpy.ndarray
        /rig/speed: stamp (s) and speed (rpm), in time order.
    truth_t_s : numpy.ndarray
        /rig/ground_truth stamps (s, the chunks' ends), in time order; per chunk, over the rub nodes:
    truth_in_contact : numpy.ndarray of bool
        Any contact in the chunk.
    truth_normal_force_n, truth_penetration_m : numpy.ndarray
        The chunk's largest normal force (N) and penetration (m).
    events : list of rotor_rig.diagnostics.Event
        The ConditionEvents the live diagnostics node published, each in its last state (cleared ones with
        ``clear_s``), ordered as `Monitor.events`; empty when the node did not run.
    event_messages : list of (Event, bool)
        Every ConditionEvent message in recorded order, with its ``active`` flag.
    last_stats : rotor_rig.rig.RigStats or None
        The last /rig/stats report (in log-time order), None when there is none.
    fault_schedules : list of rotor_rig.recording.decode.ScheduleReading
        Every /rig/fault_schedule message, in log-time order (`fault_schedule`: the one in force at the end).
    topic_counts : dict of str to int
        Messages per topic in the bag, in the order the topics first appear.
    """

    bag_dir: Path
    blocks: list[ProbeBlock] = field(default_factory=list)
    keyphasor_s: np.ndarray = field(default_factory=lambda: np.empty(0))
    speed_t_s: np.ndarray = field(default_factory=lambda: np.empty(0))
    speed_rpm: np.ndarray = field(default_factory=lambda: np.empty(0))
    truth_t_s: np.ndarray = field(default_factory=lambda: np.empty(0))
    truth_in_contact: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=bool))
    truth_normal_force_n: np.ndarray = field(default_factory=lambda: np.empty(0))
    truth_penetration_m: np.ndarray = field(default_factory=lambda: np.empty(0))
    events: list[Event] = field(default_factory=list)
    event_messages: list[tuple[Event, bool]] = field(default_factory=list)
    last_stats: RigStats | None = None
    fault_schedules: list[decode.ScheduleReading] = field(default_factory=list)
    topic_counts: dict[str, int] = field(default_factory=dict)

    @property
    def fault_schedule(self) -> FaultSchedule:
        """The fault schedule in force at the end of the recording's last run (its latest /rig/fault_schedule:
        start schedule plus live entries at their applied times); empty when the bag has none."""
        return schedule_in_force(self.fault_schedules)

    @property
    def duration_s(self) -> float:
        """Time covered by the probe blocks (s)."""
        if not self.blocks:
            return 0.0
        a, b = self.blocks[0], self.blocks[-1]
        return (b.first_sample_index + b.n_samples - a.first_sample_index) / a.fs_hz


def schedule_in_force(readings: Iterable[decode.ScheduleReading]) -> FaultSchedule:
    """The fault schedule in force at the end of a recording's last run, of its /rig/fault_schedule readings
    (the latest run's latest), empty without any."""
    readings = list(readings)
    if not readings:
        return FaultSchedule.empty()
    return max(readings, key=lambda r: (r.resets, r.sequence)).schedule


class _Decoders:
    """One `CdrDecoder` per (type, schema) met, compiled on first use; the rig's own type per topic only
    (``wanted``: rig topic names, or a mapping of topic names to the type expected there)."""

    def __init__(self, wanted: Iterable[str] | dict[str, str]) -> None:
        self.wanted = (dict(wanted) if isinstance(wanted, dict)
                       else {name: topics.TYPES[name] for name in wanted})
        self._compiled: dict[tuple[str, str], CdrDecoder] = {}

    def for_topic(self, topic: BagTopic) -> CdrDecoder | None:
        """The decoder of a rig topic's messages, None for another topic or a foreign type on a rig name."""
        if self.wanted.get(topic.name) != topic.type_name:
            return None
        key = (topic.type_name, topic.schema_text)
        decoder = self._compiled.get(key)
        if decoder is None:
            # A bag written without schemas (none seen so far) still reads, with the installed definition.
            text = topic.schema_text or message_definition(topic.type_name).text
            decoder = self._compiled[key] = CdrDecoder(topic.type_name, text)
        return decoder


def _decode(decoder: CdrDecoder, data: bytes, topic: str, where: str, log_time_ns: int) -> dict[str, Any]:
    try:
        return decoder.decode(data)
    except CdrError as e:  # bytes that do not decode as the type (CRC-clean, yet wrong)
        why = " ".join(str(e).split()) or type(e).__name__
        raise RotorRigError(f"cannot decode a {topic} message{where} at log time {log_time_ns} ns: "
                            f"{why}") from None


def read_recording(path: str | os.PathLike[str]) -> RigRecording:
    """Read a recording (a run directory, a bag directory or an ``.mcap`` file) into a `RigRecording`, in one
    pass over the bag.

    Raises
    ------
    RotorRigError
        Nothing there, no MCAP file, a file cut short or damaged (one line: the file and where), or a bag
        holding none of the rig's data topics (a foreign bag: "no rig messages in ...").
    """
    bag_dir = resolve_bag(path)
    rec = RigRecording(bag_dir)
    kp: list[float] = []
    speed: list[tuple[float, float]] = []
    truth: list[tuple[float, bool, float, float]] = []
    decoders = _Decoders(topics.TYPES)
    counts = rec.topic_counts
    stream = BagStream(bag_dir)
    for message in stream:
        topic = message.topic.name
        counts[topic] = counts.get(topic, 0) + 1
        decoder = decoders.for_topic(message.topic)
        if decoder is None:
            continue  # not ours, or a foreign type on one of our topic names
        msg = _decode(decoder, message.data, topic, f" of {bag_dir}", message.log_time_ns)
        value = _TO_LIBRARY[topic](msg)
        if topic == topics.PROBES:
            rec.blocks.append(value)
        elif topic == topics.KEYPHASOR:
            kp.append(value)
        elif topic == topics.SPEED:
            speed.append((value.t_s, value.speed_rpm))
        elif topic == topics.GROUND_TRUTH:
            truth.append((value.t_s, value.in_contact, value.normal_force_n, value.penetration_m))
        elif topic == topics.STATS:
            rec.last_stats = value
        elif topic == topics.FAULT_SCHEDULE:
            rec.fault_schedules.append(value)
        else:
            rec.event_messages.append((value.event, value.active))
    if stream.error:
        raise RotorRigError(stream.error)
    if not rec.blocks and not kp and not speed:
        raise RotorRigError(f"no rig messages in {bag_dir} (none on {topics.PROBES}, {topics.KEYPHASOR} "
                            f"or {topics.SPEED})")
    rec.blocks.sort(key=lambda b: b.first_sample_index)
    rec.keyphasor_s = np.array(sorted(kp))
    speed.sort()
    rec.speed_t_s = np.array([t for t, _ in speed])
    rec.speed_rpm = np.array([v for _, v in speed])
    truth.sort()
    rec.truth_t_s = np.array([t[0] for t in truth])
    rec.truth_in_contact = np.array([t[1] for t in truth], dtype=bool)
    rec.truth_normal_force_n = np.array([t[2] for t in truth])
    rec.truth_penetration_m = np.array([t[3] for t in truth])
    last: dict[tuple, Event] = {}
    for e, _active in rec.event_messages:
        last[(e.condition, e.probe, e.onset_s, e.revolution)] = e
    rec.events = sorted(last.values(), key=lambda e: (e.onset_s, e.condition, e.probe, e.revolution))
    return rec


def stream_recording(path: str | os.PathLike[str],
                     wanted: Iterable[str] = STREAMED_TOPICS) -> Iterator[tuple[str, Any]]:
    """(topic, library object) for the recording's messages on ``wanted`` topics, in log-time order, holding
    no more than the stream's reordering window (a 10-minute recording, ~1 GB of probe blocks, in constant
    memory).

    The objects: a `ProbeBlock` (/rig/probes), a keyphasor instant in s (/rig/keyphasor), a `SpeedReading`
    (/rig/speed), a `TruthReading` (/rig/ground_truth), a `rotor_rig.rig.RigStats` (/rig/stats), an
    `EventMessage` (/rig/diagnostics/events) and a `ScheduleReading` (/rig/fault_schedule).

    Raises
    ------
    RotorRigError
        No such recording, no MCAP file, or a file cut short or damaged (one line: the file and where),
        after the messages before the damage.
    """
    decoders = _Decoders(wanted)
    stream = BagStream(resolve_bag(path), topics=list(decoders.wanted))
    for m in stream:
        decoder = decoders.for_topic(m.topic)
        if decoder is None:
            continue  # a foreign type on one of the rig's topic names
        name = m.topic.name
        yield name, _TO_LIBRARY[name](_decode(decoder, m.data, name, "", m.log_time_ns))
    if stream.error:
        raise RotorRigError(stream.error)


def recorded_events(path: str | os.PathLike[str], topic: str = topics.EVENTS) -> list[Event]:
    """The ConditionEvents recorded on ``topic`` (by default the rig's, /rig/diagnostics/events; any
    detector node's), each in its last state, ordered as `Monitor.events` (as `RigRecording.events`).

    Raises
    ------
    ConfigError
        ``topic`` is not in the bag, or holds another type (naming the bag's ConditionEvent topics).
    RotorRigError
        No such recording, or a damaged one.
    """
    from rotor_rig.bag.reader import committed_counts
    from rotor_rig.errors import ConfigError

    bag = resolve_bag(path)
    type_name = topics.TYPES[topics.EVENTS]
    decoders = _Decoders({topic: type_name})
    stream = BagStream(bag, topics=[topic])
    last: dict[tuple, Event] = {}
    for m in stream:
        decoder = decoders.for_topic(m.topic)
        if decoder is None:
            raise ConfigError("--events-topic", topic, f"a topic of {type_name} messages (it holds "
                                                       f"{m.topic.type_name} in {bag})")
        e = decode.event_message(_decode(decoder, m.data, topic, f" of {bag}", m.log_time_ns)).event
        last[(e.condition, e.probe, e.onset_s, e.revolution)] = e
    if stream.error:
        raise RotorRigError(stream.error)
    counts = committed_counts(bag) if bag.is_dir() else {}
    if not last and counts and topic not in counts:
        raise ConfigError("--events-topic", topic, f"a topic recorded in {bag} (it has: "
                          + ", ".join(sorted(counts)) + ")")
    return sorted(last.values(), key=lambda e: (e.onset_s, e.condition, e.probe, e.revolution))


def recording_span_s(path: str | os.PathLike[str]) -> float | None:
    """Log-time span of the recording (s) from the MCAP summaries, None when a file has none (a recording cut
    short before its index was written) or holds no message."""
    try:
        span = bag_time_range(path)
    except BagError:
        return None
    return None if span is None else (span[1] - span[0]) / 1e9

