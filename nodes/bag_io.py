"""Reading a recorded rig bag back (`read_rig_bag`) and diagnosing it offline (`diagnose_recording`).

The recording is a run directory, a bag directory or an ``.mcap`` file (`rotor_rig.bag.reader.resolve_bag`);
messages are read with `rotor_rig.bag.reader.BagStream` (CRCs checked; a cut or damaged file is one error line
saying where) and decoded with rclpy's CDR deserializer (``rotor_rig_msgs`` must be installed).
`diagnose_recording` feeds a `rotor_rig.diagnostics.Monitor` the probe blocks, keyphasor instants and speed
readings in the order the simulator published them (by time: a chunk's block at its first sample, its
keyphasor pulses, its speed at its last sample), as the live diagnostics node receives them, so offline and
live give the same events.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rotor_rig.bag.reader import BagStream, bag_files, resolve_bag
from rotor_rig.diagnostics import Event, Features, Monitor, MonitorConfig
from rotor_rig.errors import RotorRigError
from rotor_rig.probes import ProbeBlock

__all__ = ["LIVE_KEYPHASOR_LATENCY_S", "RigRecording", "diagnose_recording", "monitor_config", "read_rig_bag"]

#: How late (s of data) a keyphasor pulse may come after the samples before the monitor declares it lost.
#: The live node's executor takes one message per subscription in turn, so when it falls behind at a speed
#: where pulses outnumber blocks (above 6000 rpm at 10-ms blocks), the pulses lag the blocks by a growing
#: amount; the library's 0.1 s would then raise lost-keyphasor faults that the data do not have. The onset
#: of a real loss does not depend on this (it is 1.5 expected revolutions after the last pulse), only when
#: it is declared. Live and offline use the same value, so they agree.
LIVE_KEYPHASOR_LATENCY_S = 1.0


def monitor_config(cfg: Any = None) -> MonitorConfig:
    """The monitor's settings of the live node and of `diagnose_recording`: ``MonitorConfig.from_rig(cfg)``
    with `LIVE_KEYPHASOR_LATENCY_S`."""
    return MonitorConfig.from_rig(cfg, keyphasor_latency_s=LIVE_KEYPHASOR_LATENCY_S)


@dataclass
class RigRecording:
    """What a rig bag holds, as arrays and library objects.

    Attributes
    ----------
    bag_dir : Path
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
    topic_counts : dict of str to int
        Messages per topic in the bag.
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
    topic_counts: dict[str, int] = field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        """Time covered by the probe blocks (s)."""
        if not self.blocks:
            return 0.0
        a, b = self.blocks[0], self.blocks[-1]
        return (b.first_sample_index + b.n_samples - a.first_sample_index) / a.fs_hz


def rig_bag_files(bag_dir: str | Path) -> list[Path]:
    """The MCAP files of a recording: a run directory, a bag directory or an ``.mcap`` file
    (`rotor_rig.bag.reader.bag_files`; a BagError, a RotorRigError, when there is none)."""
    return bag_files(bag_dir)


def read_rig_bag(bag_dir: str | Path) -> RigRecording:
    """Read a recording (a run directory, a bag directory or an ``.mcap`` file) into a `RigRecording`.

    Raises
    ------
    RotorRigError
        Nothing there, no MCAP file, a file cut short or damaged (one line: the file and where), or a bag
        holding none of the rig's data topics (a foreign bag: "no rig messages in ...").
    """
    from rclpy.serialization import deserialize_message

    from nodes import convert, topics

    bag_dir = resolve_bag(bag_dir)
    rec = RigRecording(bag_dir)
    kp: list[float] = []
    speed: list[tuple[float, float]] = []
    truth: list[tuple[float, bool, float, float]] = []
    read = (topics.PROBES, topics.KEYPHASOR, topics.SPEED, topics.GROUND_TRUTH, topics.EVENTS)
    decoders: dict[str, Callable[[bytes], Any]] = {
        t.name: (lambda data, t=t: deserialize_message(data, t.msgtype)) for t in read}
    type_names = {t.name: t.type_name for t in read}
    stream = BagStream(bag_dir)
    for message in stream:
        topic = message.topic.name
        rec.topic_counts[topic] = rec.topic_counts.get(topic, 0) + 1
        decode = decoders.get(topic)
        if decode is None or message.topic.type_name != type_names[topic]:
            continue  # not ours, or a foreign type on one of our topic names
        try:
            msg = decode(message.data)
        except Exception as e:  # noqa: BLE001 - bytes that do not decode as the type (CRC-clean, yet wrong)
            why = " ".join(str(e).split()) or type(e).__name__
            raise RotorRigError(f"cannot decode a {topic} message of {bag_dir} at log time "
                                f"{message.log_time_ns} ns: {why}") from None
        if topic == topics.PROBES.name:
            rec.blocks.append(convert.probe_block_from_msg(msg))
        elif topic == topics.KEYPHASOR.name:
            kp.append(convert.keyphasor_from_msg(msg))
        elif topic == topics.SPEED.name:
            speed.append((convert.stamp_s(msg.header.stamp), float(msg.speed_rpm)))
        elif topic == topics.GROUND_TRUTH.name:
            truth.append((convert.stamp_s(msg.header.stamp), any(r.in_contact for r in msg.rub),
                          max((r.normal_force_n for r in msg.rub), default=0.0),
                          max((r.penetration_m for r in msg.rub), default=0.0)))
        else:
            rec.event_messages.append((convert.event_from_msg(msg), bool(msg.active)))
    if stream.error:
        raise RotorRigError(stream.error)
    if not rec.blocks and not kp and not speed:
        raise RotorRigError(f"no rig messages in {bag_dir} (none on {topics.PROBES.name}, "
                            f"{topics.KEYPHASOR.name} or {topics.SPEED.name})")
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


def feed_order(rec: RigRecording) -> list[tuple[str, Any]]:
    """The monitor's inputs in publication order: ("block", ProbeBlock), ("keyphasor", t_s) and
    ("speed", (t_s, rpm)), sorted by time in integer ns (a block at its first sample), ties in that order."""
    from nodes.convert import s_to_ns

    items: list[tuple[int, int, int, str, Any]] = []
    for i, b in enumerate(rec.blocks):
        items.append((b.t0_ns, 0, i, "block", b))
    for i, t in enumerate(rec.keyphasor_s):
        items.append((s_to_ns(float(t)), 1, i, "keyphasor", float(t)))
    for i, (t, v) in enumerate(zip(rec.speed_t_s, rec.speed_rpm, strict=True)):
        items.append((s_to_ns(float(t)), 2, i, "speed", (float(t), float(v))))
    items.sort(key=lambda x: x[:3])
    return [(kind, payload) for *_, kind, payload in items]


def diagnose_recording(rec: RigRecording, cfg: Any = None,
                       on_features: Callable[[list[Features]], None] | None = None) -> Monitor:
    """Run a `Monitor` (`monitor_config` of ``cfg``; default: the shipped preset) over a recording, in the
    live node's order (`feed_order`); ``on_features`` gets each batch of features as produced."""
    m = Monitor(monitor_config(cfg))
    for kind, payload in feed_order(rec):
        if kind == "block":
            out = m.feed_block(payload)
        elif kind == "keyphasor":
            out = m.feed_keyphasor(payload)
        else:
            out = m.feed_speed(*payload)
        if on_features is not None and out:
            on_features(out)
    return m
