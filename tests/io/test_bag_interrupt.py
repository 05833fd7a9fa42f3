"""A Ctrl-C at any point of `BagWriter.write` leaves a writer that close() turns into a complete bag.

CPython runs a Python signal handler (which raises KeyboardInterrupt, or calls ``close()`` in a handler of
the user's) only where its interpreter checks for pending signals: on the way out of a call, at a function's
start (RESUME) and at a backward jump. The test delivers the "signal" at each such point of the writer's own
code in turn, by trace and profile functions, and checks what an independent reader (rosbags) makes of the
bag afterwards. A child process sent real signals (test_bag.py) samples the same
points at random; this walks all of them.
"""

from __future__ import annotations

import dis
import platform
import sys
import threading
from pathlib import Path
from types import CodeType, FrameType

import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.rosbag2 import Reader
from std_msgs.msg import String

import rotor_rig.bag._layout
import rotor_rig.bag.writer
from rotor_rig.bag import BagWriter
from rotor_rig.errors import BagError

pytestmark = pytest.mark.skipif(platform.python_implementation() != "CPython", reason="CPython only")

TRACED = {rotor_rig.bag.writer.__file__, rotor_rig.bag._layout.__file__}
# CPython 3.11-3.13 ceval checks for pending signals (CHECK_EVAL_BREAKER) in these instructions, and on the
# way out of every call; an exception raised there belongs to that instruction (its try block).
CHECKED_IN = {"JUMP_BACKWARD", "RESUME"}
BEFORE = 3  # messages written (not yet committed) before the interrupted calls
DURING = 1  # writes and commits (each closes a chunk) during which the signal comes


_OPNAMES: dict[CodeType, dict[int, str]] = {}


class SignalAt:
    """Trace and profile functions that "deliver a signal" at the n-th signal point of the traced code.

    The points: the end of every call made by the traced code, Python (the callee's ``return`` event,
    where an exception propagates out of the call) or C (``c_return``, likewise), and the instruction after
    a RESUME or a backward jump in the traced code.
    """

    def __init__(self, n: int, deliver) -> None:
        self.n, self.deliver = n, deliver
        self.seen = 0
        self.last: dict[int, str] = {}

    def point(self) -> None:
        self.seen += 1
        if self.seen == self.n:
            self.deliver()

    def install(self) -> None:
        sys.setprofile(self.profile)
        sys.settrace(self.trace)

    @staticmethod
    def remove() -> None:
        sys.settrace(None)
        sys.setprofile(None)

    def trace(self, frame: FrameType, event: str, arg: object):
        if frame.f_code.co_filename in TRACED:
            frame.f_trace_opcodes = True
            return self.traced
        if frame.f_back is not None and frame.f_back.f_code.co_filename in TRACED:
            return self.callee  # a call the traced code makes: only its return matters
        return None

    def callee(self, frame: FrameType, event: str, arg: object):
        if event == "return":
            self.point()
        return None

    def traced(self, frame: FrameType, event: str, arg: object):
        if event == "return":
            if frame.f_back is not None and frame.f_back.f_code.co_filename in TRACED:
                self.point()
            return None
        if event != "opcode":
            return self.traced
        code = frame.f_code
        names = _OPNAMES.get(code)
        if names is None:
            names = _OPNAMES[code] = {i.offset: i.opname for i in dis.get_instructions(code)}
        previous = self.last.get(id(frame))
        self.last[id(frame)] = names.get(frame.f_lasti, "")
        if previous in CHECKED_IN:
            self.point()
        return self.traced

    def profile(self, frame: FrameType, event: str, arg: object) -> None:
        if event == "c_return" and frame.f_code.co_filename in TRACED:
            self.point()


def _interrupt() -> None:
    raise KeyboardInterrupt


def _case(bag_dir: Path, n: int, mode: str, out: dict) -> None:
    """Write BEFORE messages, then DURING more with the signal at point ``n``, then close as the program
    would (the ``with`` block's exit); record what happened in ``out``."""
    # Every write closes a chunk, every flush commits; the background thread stays idle.
    bag = BagWriter(bag_dir, chunk_size=64, flush_interval_s=3600.0)
    channel = bag.add_topic("/chatter", "std_msgs/msg/String")
    msg = String()
    for i in range(BEFORE):
        msg.data = str(i)
        bag.write(channel, 1_000 + i, serialize_message(msg))
    tracer = SignalAt(n, _interrupt if mode == "raise" else bag.close)
    out["outcome"] = "completed"
    try:
        tracer.install()
        for i in range(BEFORE, BEFORE + DURING):
            msg.data = str(i)
            bag.write(channel, 1_000 + i, serialize_message(msg))
            bag.flush()
    except KeyboardInterrupt:
        out["outcome"] = "interrupted"
    except BagError:
        out["outcome"] = "closed"  # a write after the handler's close()
    finally:
        tracer.remove()
        out["points"] = tracer.seen
    bag.close()
    out["closed"] = True


@pytest.mark.parametrize("mode", ["raise", "close"])
def test_a_signal_at_any_point_of_write_leaves_a_complete_bag(tmp_path: Path, mode: str) -> None:
    n = 0
    while True:
        n += 1
        out: dict = {}
        # In a thread of its own, so that a close() that hangs (a lock left held) fails the test.
        worker = threading.Thread(target=_case, args=(tmp_path / f"bag{n}", n, mode, out), daemon=True)
        worker.start()
        worker.join(20.0)
        where = f"signal at point {n} ({mode})"
        assert not worker.is_alive(), f"{where}: close() hung"
        assert out.get("closed"), f"{where}: {out}"
        with Reader(tmp_path / f"bag{n}") as reader:
            assert reader.message_count == sum(c.msgcount for c in reader.connections), where
            strings = [deserialize_message(raw, String).data for _, _, raw in reader.messages()]
        # Every message the writer took is there, once, in order; none half written.
        assert strings == [str(i) for i in range(len(strings))], where
        assert BEFORE <= len(strings) <= BEFORE + DURING, where
        if out["outcome"] == "completed":
            assert len(strings) == BEFORE + DURING, where
        if out["points"] < n:  # the signal never came: every point has been tried
            break
    assert n > 100  # the walk reached the chunk and commit code, not just the entry of write()
