"""Play a rosbag2 MCAP bag back to topics with its original timing, as ``ros2 bag play`` does.

Messages go out as the recorded CDR bytes (nothing is deserialised) on publishers with the QoS the bag
recorded for each topic, at their log times scaled by ``rate``. With ``clock`` the player publishes
/clock itself, the bag time of the message about to be sent (and the recorded /clock is not replayed, so
that there is one time source). Topics whose type is not installed are skipped with a warning.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from nodes.matching import READER_SETTLE_S
from rotor_rig.bag.reader import BagStream, BagTopic, bag_topics
from rotor_rig.bag.types import QosProfile

CLOCK_TOPIC = "/clock"
ACK_TIMEOUT_S = 10.0  # at the end, how long reliable subscribers may take to acknowledge the last messages


@dataclass
class PlayResult:
    """What a play did: messages sent per topic, topics skipped (and why), where reading stopped."""

    sent: dict[str, int] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)
    error: str | None = None
    loops: int = 0


def message_class(type_name: str) -> type | None:
    """The Python class of ``pkg/msg/Type``, or None when that package is not installed."""
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        return None
    try:
        return getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])
    except (ImportError, AttributeError):
        return None


def rclpy_qos(recorded: Sequence[QosProfile]) -> QoSProfile:
    """A publisher QoS that serves the subscribers the recorded publishers served.

    Several offered profiles (one per publisher) combine as ros2 bag play does: reliable and transient local
    only if every publisher offered them. No record: reliable, keep last 10, volatile.
    """
    if not recorded:
        return QoSProfile(depth=10)
    reliable = all(q.reliability == "reliable" for q in recorded)
    transient = all(q.durability == "transient_local" for q in recorded)
    depth = max(max(q.depth for q in recorded), 1)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE)


class PlayerNode(Node):
    """Publishers for a bag's topics, created as the stream meets them."""

    def __init__(self, clock: bool) -> None:
        super().__init__("rig_player")
        self.publishers_by_topic: dict[str, object] = {}
        self.clock_pub = self.create_publisher(Clock, CLOCK_TOPIC, QoSProfile(depth=100)) if clock else None

    def publisher_for(self, topic: BagTopic, result: PlayResult, warn: Callable[[str], None]):
        if topic.name in self.publishers_by_topic:
            return self.publishers_by_topic[topic.name]
        pub = None
        if topic.encoding != "cdr":
            reason = f"message encoding {topic.encoding!r}, not cdr"
        elif (cls := message_class(topic.type_name)) is None:
            reason = f"type {topic.type_name!r} is not installed"
        else:
            pub = self.create_publisher(cls, topic.name, rclpy_qos(topic.qos))
            reason = ""
        if pub is None:
            result.skipped[topic.name] = reason
            warn(f"skipping {topic.name}: {reason}")
        self.publishers_by_topic[topic.name] = pub
        return pub


def play(bag: str, *, rate: float = 1.0, loop: bool = False, start_offset_s: float = 0.0,
         topics: Sequence[str] | None = None, clock: bool = False, warn: Callable[[str], None] = print,
         wait_for_subscribers_s: float = 0.0, should_stop: Callable[[], bool] = lambda: False) -> PlayResult:
    """Play ``bag`` (directory or .mcap); rclpy must be initialised by the caller.

    Parameters
    ----------
    rate : float
        Playback speed (> 0): 2 plays twice as fast.
    loop : bool
        Start over at the end, until ``should_stop`` or Ctrl-C.
    start_offset_s : float
        Skip this much of the bag from its first message (s, >= 0).
    topics : sequence of str, optional
        Only these topics.
    clock : bool
        Publish /clock from the bag time instead of replaying the recorded /clock.
    wait_for_subscribers_s : float
        Before playing, wait up to this long for every topic's first subscriber (s).
    """
    node = PlayerNode(clock)
    result = PlayResult()
    try:
        wanted = set(topics) if topics else None
        for topic in bag_topics(bag).values():
            if (wanted is None or topic.name in wanted) and not (clock and topic.name == CLOCK_TOPIC):
                node.publisher_for(topic, result, warn)
        _await_subscribers(node, wait_for_subscribers_s)
        first_ns, error = _first_log_time(bag, topics)
        if first_ns is None:
            result.error = error or "no messages to play"
            return result
        start_ns = first_ns + int(round(start_offset_s * 1e9))
        while True:
            result.loops += 1
            stream = BagStream(bag, topics=topics, start_ns=start_ns)
            wall0: float | None = None
            bag0 = start_ns
            for m in stream:
                if should_stop():
                    return result
                if clock and m.topic.name == CLOCK_TOPIC:
                    continue
                pub = node.publisher_for(m.topic, result, warn)
                if pub is None:
                    continue
                if wall0 is None:
                    wall0 = time.monotonic()
                due = wall0 + (m.log_time_ns - bag0) * 1e-9 / rate
                while (delay := due - time.monotonic()) > 0:
                    if should_stop():
                        return result
                    time.sleep(min(delay, 0.05))
                if node.clock_pub is not None:
                    node.clock_pub.publish(_clock(m.log_time_ns))
                pub.publish(m.data)
                result.sent[m.topic.name] = result.sent.get(m.topic.name, 0) + 1
            if stream.error:
                result.error = stream.error
                return result
            if not loop:
                return result
    finally:
        _await_acks(node, ACK_TIMEOUT_S)
        node.destroy_node()


def _await_acks(node: PlayerNode, timeout_s: float) -> None:
    """Before the publishers go: let reliable subscribers acknowledge what was sent (a writer destroyed
    with samples in flight loses them)."""
    from rclpy.duration import Duration

    deadline = time.monotonic() + timeout_s
    for pub in [p for p in node.publishers_by_topic.values() if p is not None]:
        left = deadline - time.monotonic()
        if left <= 0:
            return
        pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))


def _first_log_time(bag: str, topics: Sequence[str] | None) -> tuple[int | None, str | None]:
    """The earliest log time, or None and why (a bag damaged before its first message says where)."""
    stream = BagStream(bag, topics=topics)
    for m in stream:  # the reorder window makes the first message yielded the earliest one
        return m.log_time_ns, None
    return None, stream.error


def _await_subscribers(node: PlayerNode, timeout_s: float) -> None:
    """Let discovery match the new publishers (up to ``timeout_s``), so the first messages are not lost."""
    deadline = time.monotonic() + timeout_s
    pubs = [p for p in node.publishers_by_topic.values() if p is not None]
    while time.monotonic() < deadline and not all(p.get_subscription_count() > 0 for p in pubs):
        rclpy.spin_once(node, timeout_sec=0.05)
    if all(p.get_subscription_count() > 0 for p in pubs):
        settled = time.monotonic() + READER_SETTLE_S  # the readers' side of the match
        while time.monotonic() < settled:
            rclpy.spin_once(node, timeout_sec=0.05)


def _clock(t_ns: int) -> Clock:
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = divmod(int(t_ns), 1_000_000_000)
    return msg
