"""Child process of test_spin.py: a node (spun by `nodes.spin.run_node`) whose one callback is busy in Python.

usage: python _busy_node.py DIR

The timer callback writes DIR/entered, then runs Python code for BUSY_S seconds and writes DIR/finished;
the node's ``close()`` writes DIR/closed. The test signals the process while the callback is busy.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from rclpy.node import Node

from nodes.spin import run_node

BUSY_S = 2.0


class BusyNode(Node):
    def __init__(self, out: Path) -> None:
        super().__init__("busy_node")
        self.out = out
        self.timer = self.create_timer(0.05, self._busy)

    def _busy(self) -> None:
        self.timer.cancel()
        (self.out / "entered").touch()
        end = time.monotonic() + BUSY_S
        n = 0
        while time.monotonic() < end:  # bytecode all the way: a Python signal handler runs in here
            n += 1
        (self.out / "finished").write_text(str(n))

    def close(self) -> None:
        (self.out / "closed").touch()


if __name__ == "__main__":
    out = Path(sys.argv[1])
    sys.exit(run_node(lambda: BusyNode(out), "busy_node", sys.argv[:1]))
