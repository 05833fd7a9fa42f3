"""Child process of test_msgs.py: publish ProbeBlocks on a topic once a subscriber has matched.

usage: python _probe_publisher.py TOPIC COUNT

ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE and ROS_LOG_DIR come from the environment. Once every block is
acknowledged by the subscriber it prints "acked" and keeps its publisher until its standard input closes (so
the test can still see it in the graph), then exits 0; it exits 2 when no subscriber matched or acknowledged
within the timeout.
"""

from __future__ import annotations

import array
import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rotor_rig_msgs.msg import ProbeBlock

MATCH_TIMEOUT_S = 20.0
N_CHANNELS = 4
SAMPLES_PER_CHANNEL = 256
SAMPLE_RATE_HZ = 25_600.0
# The QoS of /rig/probes in msgs_schema/README.md.
QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE)


def make_block(i: int) -> ProbeBlock:
    """Block i of a contiguous run: sample k of channel c holds c + 1e-6 * (absolute sample index) [m]."""
    n = SAMPLES_PER_CHANNEL
    first = i * n
    msg = ProbeBlock()
    t_ns = round(first / SAMPLE_RATE_HZ * 1e9)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
    msg.header.frame_id = "rig"
    msg.sample_rate_hz = SAMPLE_RATE_HZ
    msg.channel_names = [f"probe{c}" for c in range(N_CHANNELS)]
    msg.mounting_angles_deg = [45.0 + 90.0 * (c % 2) for c in range(N_CHANNELS)]
    msg.nodes = [3 + c // 2 for c in range(N_CHANNELS)]
    msg.units = "m"
    msg.samples_per_channel = n
    msg.data = array.array("d", (c + 1e-6 * (first + k) for c in range(N_CHANNELS) for k in range(n)))
    msg.first_sample_index = first
    return msg


def main(argv: list[str]) -> int:
    topic, count = argv[1], int(argv[2])
    rclpy.init()
    node = rclpy.create_node("probe_publisher_child")
    try:
        pub = node.create_publisher(ProbeBlock, topic, QOS)
        deadline = time.monotonic() + MATCH_TIMEOUT_S
        while pub.get_subscription_count() == 0:
            if time.monotonic() > deadline:
                print(f"no subscriber on {topic} after {MATCH_TIMEOUT_S} s", file=sys.stderr)
                return 2
            time.sleep(0.01)
        for i in range(count):
            pub.publish(make_block(i))
        if not pub.wait_for_all_acked(Duration(seconds=MATCH_TIMEOUT_S)):
            print(f"blocks on {topic} not acknowledged after {MATCH_TIMEOUT_S} s", file=sys.stderr)
            return 2
        print("acked", flush=True)
        sys.stdin.read()
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main(sys.argv))
