"""Whether a node's writers have matched the readers it waits for, before it sends what they must not miss."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from rclpy.node import Node
from rclpy.publisher import Publisher

# How long a writer that has matched a reader waits before sending what that reader must not miss. The reader
# matches the writer on its own discovery, often a little later, and a volatile reader drops what was sent
# before (a bag lacked a command sent at once, every acknowledgement awaited: acknowledged as not wanted).
# 1 s was not always enough on a loaded 2-core machine (a clean clone's bag lacked a refused fault command).
READER_SETTLE_S = 2.0


def writers_matched(node: Node, publishers: Mapping[str, Publisher], awaited: Iterable[str]) -> bool:
    """Every ``awaited`` node subscribes to some of the topics of ``publishers`` (topic name -> publisher),
    and each publisher has matched every subscription the graph shows on its topic.

    The graph showing a subscription is not enough: a writer matches a discovered reader a little later. A
    node announces its endpoints together, in one discovery burst, so one of them seen means all are. The
    reader's side of the match is not seen here: wait READER_SETTLE_S after this first holds.
    """
    seen: set[str] = set()
    for name, pub in publishers.items():
        infos = node.get_subscriptions_info_by_topic(name)
        seen |= {i.node_name for i in infos}
        if pub.get_subscription_count() < len(infos):
            return False
    return set(awaited) <= seen
