"""The process main of every rig node: spin one node on a SingleThreadedExecutor until Ctrl-C or shutdown.

Bad configuration (a `RotorRigError`, `ValueError` or rclpy `ParameterException`, e.g. a parameter of the
wrong type, from the node's constructor or callbacks) exits with
code 2 and one line naming what is wrong; a shutdown or SIGINT exits 0 after the node's ``close()`` (if it
has one) and ``destroy_node()``.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from rotor_rig.errors import RotorRigError


def run_node(make_node: Callable[[], Node], name: str, args: Sequence[str] | None = None) -> int:
    """Create the node with ``make_node`` and spin it; return the process exit code."""
    rclpy.init(args=args)
    node = None
    try:
        node = make_node()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        executor.spin()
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
