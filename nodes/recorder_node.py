"""RecorderNode: stores the rig topics, as raw CDR, in a rosbag2 bag directory through `BagWriter`."""

from __future__ import annotations

import sys

from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile

from nodes import topics
from nodes.spin import run_node
from rotor_rig.bag import BagWriter

SUBSCRIBER_DEPTH = 1000


class RecorderNode(Node):
    """Subscribes with ``raw=True`` to each topic of `topics.RECORDED` (or the ``topics`` parameter)."""

    def __init__(self) -> None:
        super().__init__("rig_recorder")
        bag_dir = self.declare_parameter("bag_dir", "").value
        names = self.declare_parameter("topics", Parameter.Type.STRING_ARRAY).value
        if not bag_dir:
            raise ValueError("parameter bag_dir is required (a new or empty directory)")
        known = {t.name: t for t in topics.RECORDED}
        unknown = sorted(set(names or ()) - set(known))
        if unknown:
            raise ValueError(f"topics {unknown}: not rig topics; known are {sorted(known)}")
        selected = [known[n] for n in names] if names else list(topics.RECORDED)
        self.writer = BagWriter(bag_dir)
        self.count = 0
        for t in selected:
            channel = self.writer.add_topic(t.name, t.type_name, t.bag_qos())
            # A deeper queue than offered (e.g. /clock keeps 1) so a busy recorder drops nothing.
            qos = QoSProfile(depth=max(t.qos.depth, SUBSCRIBER_DEPTH), durability=t.qos.durability)
            self.create_subscription(t.msgtype, t.name, self._writer_for(channel), qos, raw=True)
        self.get_logger().info(f"recording {len(selected)} topics into {bag_dir}")

    def _writer_for(self, channel: int):
        def write(data: bytes) -> None:
            self.writer.write(channel, self.get_clock().now().nanoseconds, data)
            self.count += 1
        return write

    def close(self) -> None:
        """Commit and close the bag (idempotent)."""
        if not self.writer.closed:
            self.writer.close()
            self.get_logger().info(f"bag closed after {self.count} messages")


def main(args: list[str] | None = None) -> int:
    return run_node(RecorderNode, "rig_recorder", args)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
