"""What the rig commands share of ROS: the node processes and their parameters, the timeouts, rclpy start-up,
signals, and `RigWatcher`, the supervisor-side node that watches the graph, /clock and /rig/stats.

rclpy, the ROS messages and ``nodes`` are imported inside the functions only (the layer rule of
`rotor_rig.cli`).
"""

from __future__ import annotations

import argparse
import signal
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ...errors import RotorRigError

CHUNK_S = 0.01  # the simulator's chunk (its default), passed explicitly so the run can count blocks
STATS_PERIOD_S = 0.25
READY_TIMEOUT_S = 60.0  # process start (numba cache, rclpy) and discovery on a loaded 2-core machine
DRAIN_TIMEOUT_S = 15.0
STALL_TIMEOUT_S = 30.0  # wall seconds without simulation progress before a run gives up

SIMULATOR, SPEED, RECORDER = "rig_simulator", "rig_speed_command", "rig_recorder"
DIAGNOSTICS, VIEWER = "rig_diagnostics", "rig_viewer"
MODULES = {SIMULATOR: "nodes.simulator_node", SPEED: "nodes.speed_command_node",
           RECORDER: "nodes.recorder_node", DIAGNOSTICS: "nodes.diagnostics_node",
           VIEWER: "nodes.viewer_node"}


class TerminatedError(Exception):
    """SIGTERM, turned into the same clean stop as Ctrl-C."""


def node_params(args: argparse.Namespace) -> dict[str, object]:
    """Parameters the simulator and the speed node share: config_file and the --set overrides."""
    params: dict[str, object] = {}
    if args.config is not None:
        params["config_file"] = str(Path(args.config).resolve())
    if args.overrides:
        params["overrides"] = list(args.overrides)
    return params


def ros_init(domain: int | None) -> Any:
    """Initialise rclpy on ``domain`` (None: the environment's) without its signal handlers (Ctrl-C stays
    KeyboardInterrupt); return the rclpy module."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
    return rclpy


def domain_text(domain: int | None) -> str:
    """The ROS_DOMAIN_ID in use, for messages."""
    import os

    return str(domain) if domain is not None else os.environ.get("ROS_DOMAIN_ID", "0 (default)")


def sigterm_as_interrupt() -> None:
    """SIGTERM stops the rig as Ctrl-C does; SIGINT raises KeyboardInterrupt even where the shell started
    us with it ignored (a background job)."""
    def handler(signum, frame):  # noqa: ARG001
        raise TerminatedError()

    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGINT, signal.default_int_handler)


def graph_gaps(node: Any, need_subs: dict[str, list[str]], need_pubs: dict[str, list[str]],
             clients: dict[str, Any]) -> list[str]:
    """What of the rig the graph does not show yet (node subscriptions / publications, services)."""
    missing = []
    for who, names in need_subs.items():
        for t in names:
            if who not in {i.node_name for i in node.get_subscriptions_info_by_topic(t)}:
                missing.append(f"{who} subscribed to {t}")
    for who, names in need_pubs.items():
        for t in names:
            if who not in {i.node_name for i in node.get_publishers_info_by_topic(t)}:
                missing.append(f"{who} publishing {t}")
    missing += [f"service {name}" for name, c in clients.items() if not c.service_is_ready()]
    return missing


class RigWatcher:
    """The supervised processes plus a supervisor-side node that watches the graph, /clock and /rig/stats."""

    def __init__(self, sup: Any, node: Any, rclpy: Any, watch_clock: bool = True) -> None:
        from rotor_rig_msgs.srv import StepChunks
        from std_srvs.srv import Trigger

        from nodes import convert, topics

        self.sup, self.node, self.rclpy = sup, node, rclpy
        self._stamp_s = convert.stamp_s
        self.clock_s = -1.0
        self.stats: list[Any] = []
        if watch_clock:  # `up` does without: at rtf 0 /clock comes faster than it would care to read
            node.create_subscription(topics.CLOCK.msgtype, topics.CLOCK.name, self._on_clock,
                                     topics.CLOCK.qos)
        node.create_subscription(topics.STATS.msgtype, topics.STATS.name, self.stats.append, topics.STATS.qos)
        self.clients = {"/rig/pause": node.create_client(Trigger, "/rig/pause"),
                        "/rig/resume": node.create_client(Trigger, "/rig/resume"),
                        "/rig/step_chunks": node.create_client(StepChunks, "/rig/step_chunks")}

    def _on_clock(self, msg: Any) -> None:
        self.clock_s = self._stamp_s(msg.clock)

    def close(self) -> None:
        """Destroy the node and shut rclpy down."""
        self.node.destroy_node()
        self.rclpy.try_shutdown()

    def check_children(self) -> None:
        """Raise a RotorRigError naming the first supervised process that died."""
        dead = self.sup.poll()
        if dead is not None:
            raise RotorRigError(self.sup.failure(dead))

    def spin_until(self, cond: Callable[[], bool], timeout_s: float, what: Callable[[], str] | str) -> None:
        """Spin the node until ``cond()``; a dead child or ``timeout_s`` is a RotorRigError (``what`` says
        what was awaited)."""
        deadline = time.monotonic() + timeout_s
        while not cond():
            self.check_children()
            if time.monotonic() > deadline:
                text = what() if callable(what) else what
                raise RotorRigError(f"timed out after {timeout_s:g} s waiting for {text}")
            self.rclpy.spin_once(self.node, timeout_sec=0.05)

    def call(self, name: str, request: Any, timeout_s: float = 10.0) -> Any:
        """Call the simulator service ``name`` and wait for its answer."""
        future = self.clients[name].call_async(request)
        self.spin_until(future.done, timeout_s, f"the answer of {name}")
        return future.result()

