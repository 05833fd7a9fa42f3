"""Child process of test_bag.py: record std_msgs/String messages at 100 messages/s until a signal ends it.

usage: python _bag_writer.py BAG_DIR {plain,handler}

Message i holds ``str(i)`` at log time ``T0_NS + i * 10 ms``. After each ``write`` returns the child prints
``i + 1`` (the number of messages the writer has accepted) on its own line. In ``plain`` mode the default
handlers apply, so SIGINT raises KeyboardInterrupt inside the ``with`` block and SIGKILL kills outright. In
``handler`` mode a SIGTERM handler calls ``BagWriter.close()`` directly; the next ``write`` then raises
BagError and the child exits 0.
"""

from __future__ import annotations

import signal
import sys
import time

from rclpy.serialization import serialize_message
from std_msgs.msg import String

from rotor_rig.bag import BagWriter
from rotor_rig.errors import BagError

T0_NS = 1_700_000_000_000_000_000
PERIOD_S = 0.01


def main(bag_dir: str, mode: str) -> int:
    with BagWriter(bag_dir, flush_interval_s=1.0) as bag:
        if mode == "handler":
            signal.signal(signal.SIGTERM, lambda signum, frame: bag.close())
        channel = bag.add_topic("/chatter", "std_msgs/msg/String")
        msg = String()
        start = time.monotonic()
        i = 0
        try:
            while True:
                msg.data = str(i)
                bag.write(channel, T0_NS + i * 10_000_000, serialize_message(msg))
                i += 1
                print(i, flush=True)
                # Paced against the start, so the rate stays 100/s whatever a write costs.
                time.sleep(max(0.0, start + i * PERIOD_S - time.monotonic()))
        except BagError:
            if mode == "handler":
                return 0
            raise
        except KeyboardInterrupt:
            return 0  # the with block closes the bag on the way out


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
