"""The process main of every rig node: spin one node on a SingleThreadedExecutor until Ctrl-C or shutdown.

Bad configuration (a `RotorRigError`, `ValueError` or rclpy `ParameterException`, e.g. a parameter of the
wrong type, from the node's constructor or callbacks) exits with
code 2 and one line naming what is wrong; a shutdown or SIGINT exits 0 after the node's ``close()`` (if it
has one) and ``destroy_node()``.

A node started by `nodes.supervisor.Supervisor` (``ROTOR_RIG_SUPERVISOR_PID`` in its environment) ends when
the supervisor does, however it ends: the kernel sends it SIGTERM when its parent dies
(``PR_SET_PDEATHSIG``), which rclpy's handler turns into the same clean stop as SIGINT. Where prctl is not
available a thread polls the parent pid instead.

A stop signal never cuts a callback short: the executor stops after the running callback. rclpy's own
handler (installed by ``rclpy.init``) shuts the context down and calls the handler it found before it; for
SIGINT that is by default Python's, which raises KeyboardInterrupt wherever the callback is (the viewer had
sent some planes of a batch of revolutions and not the others). `run_node` puts one in its place that only
notes the signal; a thread then completes the future the executor spins on, which wakes it. The context's
shutdown alone is not enough: rclpy wakes the executor with a guard condition, and an executor that woke
before the context was down went back to waiting, for good where no timer or message was left to wake it
(a speed node on a paused simulator's clock, under load).
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.task import Future

from nodes.supervisor import SUPERVISOR_PID_ENV, set_pdeathsig
from rotor_rig.errors import RotorRigError

PARENT_POLL_S = 0.5  # the fallback watch's poll period


def die_with_parent(name: str) -> bool:
    """End this process when the supervisor that started it dies; False if it is already gone.

    The check of the parent pid comes after prctl: a supervisor that died between our fork and the prctl
    call would otherwise never signal us (we would have been re-parented already).
    """
    text = os.environ.get(SUPERVISOR_PID_ENV, "")
    if not text.isdigit():
        return True  # not started by a supervisor (a test, a shell): nothing to follow
    parent = int(text)
    if not set_pdeathsig(signal.SIGTERM):
        threading.Thread(target=_watch_parent, args=(parent,), name="parent-watch", daemon=True).start()
    if os.getppid() != parent:
        print(f"{name}: the supervisor (pid {parent}) is gone: not starting", file=sys.stderr)
        return False
    return True


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os.kill(os.getpid(), signal.SIGTERM)


_stop_signalled = threading.Event()
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _stop_after_the_callback(signum: int, frame) -> None:
    """A stop signal, after rclpy's own handler: no KeyboardInterrupt, a note that `_wake_on_stop` (or
    `run_node`, for a signal before rclpy's handler was in place) acts on. Only an Event's set: this runs
    between any two bytecodes of the main thread, which never waits on that Event itself."""
    _stop_signalled.set()


def _wake_on_stop(stop: Future) -> None:
    """Complete ``stop`` once a stop signal came: the executor spinning until it is done wakes and ends."""
    _stop_signalled.wait()
    stop.set_result(True)


def run_node(make_node: Callable[[], Node], name: str, args: Sequence[str] | None = None) -> int:
    """Create the node with ``make_node`` and spin it; return the process exit code."""
    if not die_with_parent(name):
        return 1
    # Before rclpy.init, which keeps the handler it finds and calls it after its own.
    for sig in STOP_SIGNALS:
        signal.signal(sig, _stop_after_the_callback)
    rclpy.init(args=args)
    if _stop_signalled.is_set():  # Ctrl-C while rclpy was starting
        rclpy.try_shutdown()
        return 0
    node = None
    try:
        node = make_node()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        stop = Future()
        threading.Thread(target=_wake_on_stop, args=(stop,), name="stop-signal", daemon=True).start()
        executor.spin_until_future_complete(stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError:
        if rclpy.ok():  # a publish racing the SIGINT shutdown of the context is a clean stop
            raise
    except (RotorRigError, ValueError, ParameterException) as e:
        print(f"{name}: {e}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if close is not None:
                close()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
