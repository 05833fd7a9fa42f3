"""``rotor-rig cmd``: one speed command or simulator service call to a running rig, and its answer."""

from __future__ import annotations

import argparse
import math
import random
import sys
import time
from collections.abc import Callable
from typing import Any

from ...config import RigConfig
from ...errors import ConfigError, RotorRigError
from .._common import EXIT_DIVERGED, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, check_domain
from .ros import RECORDER, SIMULATOR, SPEED, domain_text, ros_init

# ----------------------------------------------------------------------------------------------------------
# rotor-rig cmd


RECORDER_GRACE_S = 5.0  # how long a command waits for a known recorder's subscription to match
DISCOVERY_GRACE_S = 2.0  # how long a command waits for a recorder to show in the graph at all

SERVICES = {"pause": "/rig/pause", "resume": "/rig/resume", "step": "/rig/step_chunks",
            "reset-sim": "/rig/reset"}


def send_rig_command(args: argparse.Namespace, cfg: RigConfig) -> int:  # noqa: ARG001
    """Send the command, print the answer (module docstring)."""
    check_domain(args.domain_id)
    if not (math.isfinite(args.timeout) and args.timeout > 0):
        raise ConfigError("--timeout", args.timeout, "a time > 0 (s)")
    name = args.rig_command
    if name == "step" and not 1 <= args.count <= 100_000:
        raise ConfigError("N", args.count, "a number of chunks in [1, 100000]")
    rclpy = ros_init(args.domain_id)
    node = rclpy.create_node(f"rotor_rig_cmd_{random.SystemRandom().randrange(16**6):06x}")
    try:
        if name in SERVICES:
            return _call_service(rclpy, node, args)
        return _send_command(rclpy, node, args)
    except KeyboardInterrupt:
        print("rotor-rig: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def _spin_for(rclpy: Any, node: Any, cond: Callable[[], bool], deadline: float) -> bool:
    while not cond():
        if time.monotonic() > deadline:
            return False
        rclpy.spin_once(node, timeout_sec=0.02)
    return True


def _no_answer(what: str, args: argparse.Namespace) -> RotorRigError:
    return RotorRigError(f"no answer from {what} within {args.timeout:g} s on ROS_DOMAIN_ID "
                         f"{domain_text(args.domain_id)}: is the rig up (rotor-rig up)?")


def _call_service(rclpy: Any, node: Any, args: argparse.Namespace) -> int:
    from rotor_rig_msgs.srv import Reset, StepChunks
    from std_srvs.srv import Trigger

    name = args.rig_command
    srv = SERVICES[name]
    if name == "step":
        client, req = node.create_client(StepChunks, srv), StepChunks.Request(count=args.count)
    elif name == "reset-sim":
        client, req = node.create_client(Reset, srv), Reset.Request(overrides=list(args.overrides))
    else:
        client, req = node.create_client(Trigger, srv), Trigger.Request()
    deadline = time.monotonic() + args.timeout
    stats: list[Any] = []
    if name == "reset-sim":
        from nodes import topics

        node.create_subscription(topics.STATS.msgtype, topics.STATS.name, stats.append, topics.STATS.qos)
    if not _spin_for(rclpy, node, client.service_is_ready, deadline):
        raise _no_answer(f"{SIMULATOR} ({srv})", args)
    if name == "reset-sim" and not _spin_for(rclpy, node, lambda: bool(stats), deadline):
        raise _no_answer(f"{SIMULATOR} (/rig/stats)", args)
    resets = stats[-1].resets if stats else 0  # before the call: the new run's reports may beat the answer
    future = client.call_async(req)
    if not _spin_for(rclpy, node, future.done, deadline):
        raise _no_answer(f"{SIMULATOR} ({srv})", args)
    resp = future.result()
    if not resp.success:
        print(f"rotor-rig: {name} refused: {resp.message}", file=sys.stderr)
        return EXIT_USAGE
    if name == "reset-sim":
        return _await_restart(rclpy, node, stats, resets, resp.message, args)
    print(f"{name}: {resp.message}")
    return EXIT_OK


def _await_restart(rclpy: Any, node: Any, stats: list[Any], before: int, message: str,
                   args: argparse.Namespace) -> int:
    """After a reset: wait for the simulator's first report of the new run that shows it computing (its
    lookahead) or stopped on an error. A rebuilt model can be accepted and still diverge at once (e.g.
    ``--set bearing.viscosity=1e-9 --set bearing.bushing=false`` at t = 0.001 s): that is this command's
    error, exit 3. SimStats.resets (``before``: its value before the call) tells the new run's reports from
    those sent before the reset."""
    n_seen = 0
    first: list[Any] = []

    def started() -> bool:
        nonlocal n_seen
        first.extend(s for s in stats[n_seen:] if s.resets > before and (s.error or s.solver_steps > 0))
        n_seen = len(stats)
        return bool(first)

    # The answer came within the timeout; the start may take a little longer (the speed node's answer to
    # /clock 0, the model's first chunks): allow the timeout again from here.
    if not _spin_for(rclpy, node, started, time.monotonic() + args.timeout):
        print(f"reset-sim: {message} (not started within {args.timeout:g} s: is the speed node running?)")
        return EXIT_OK
    if first[0].error:
        print(f"rotor-rig: reset-sim: {first[0].error}", file=sys.stderr)
        return EXIT_DIVERGED
    print(f"reset-sim: {message.split(';')[0]}; running")
    return EXIT_OK


def command_matched(node: Any, pub: Any, topic: str, statuses: list[Any]) -> Callable[[], bool]:
    """A condition to spin on before a command goes out on ``topic`` through ``pub``: matched with every
    subscriber the graph shows (the commanded node, a recorder), and the latched status received into
    ``statuses``, so the answer is the first status after it.

    A recorder the graph already knows as a node must also show its subscription: on a loaded host its
    endpoints are discovered seconds after its participant, and a command sent before that match is missing
    from the bag. So the wait lasts until the recorder's endpoints are seen at all (up to the caller's
    deadline), then RECORDER_GRACE_S more for the command topic among them: a recorder told not to record
    commands never shows that one. Once matched, READER_SETTLE_S more for the recorder's side of the match.
    """
    from rclpy.node import NodeNameNonExistentError

    from nodes.matching import READER_SETTLE_S

    since: list[float] = []
    ready: list[float] = []
    matched_at: list[float] = []

    def recorder_seen() -> bool:
        try:
            return bool(node.get_subscriber_names_and_types_by_node(RECORDER, "/"))
        except NodeNameNonExistentError:
            return False

    def matched() -> bool:
        n = pub.get_subscription_count()
        if n == 0 or n < node.count_subscribers(topic) or not statuses:
            return False
        ready[:] = ready or [time.monotonic()]
        if RECORDER not in node.get_node_names():
            # Participants are discovered one by one: a recorder not seen yet may still be there (a command
            # sent then was missing from the bag), so a rig without one is believed only after a while.
            return time.monotonic() - ready[0] >= DISCOVERY_GRACE_S
        if any(i.node_name == RECORDER for i in node.get_subscriptions_info_by_topic(topic)):
            # Our writer has matched the recorder's reader; now its reader's side (`nodes.matching`).
            matched_at[:] = matched_at or [time.monotonic()]
            return time.monotonic() - matched_at[0] >= READER_SETTLE_S
        if not recorder_seen():
            return False
        since[:] = since or [time.monotonic()]
        return time.monotonic() - since[0] >= RECORDER_GRACE_S

    return matched


def _send_command(rclpy: Any, node: Any, args: argparse.Namespace) -> int:
    from rclpy.qos import QoSProfile
    from rotor_rig_msgs.msg import SpeedCommand

    from nodes import topics

    name = args.rig_command
    cmd_id = random.SystemRandom().randint(1, 2**32 - 1)
    msg = SpeedCommand(command=name, id=cmd_id)
    if name == "goto":
        msg.target_rpm, msg.rate_rpm_per_s = args.to_rpm, args.rate
    elif name in ("runup", "coastdown"):
        msg.from_rpm, msg.to_rpm, msg.rate_rpm_per_s = args.from_rpm, args.to_rpm, args.rate
    elif name == "dwell":
        msg.duration_s = args.seconds
    elif name == "profile":
        msg.profile = args.text
    statuses: list[Any] = []
    status_qos = QoSProfile(depth=50, durability=topics.SPEED_STATUS.qos.durability)
    st, ct = topics.SPEED_STATUS, topics.SPEED_COMMAND
    node.create_subscription(st.msgtype, st.name, statuses.append, status_qos)
    pub = node.create_publisher(ct.msgtype, ct.name, ct.qos)
    deadline = time.monotonic() + args.timeout
    matched = command_matched(node, pub, ct.name, statuses)
    ok = _spin_for(rclpy, node, matched, deadline)
    if not ok:
        raise _no_answer(f"{SPEED} (/rig/speed_command, /rig/speed_status)", args)
    n_before = len(statuses)
    pub.publish(msg)
    answer: list[Any] = []

    def answered() -> bool:
        answer.extend(s for s in statuses[n_before:] if s.command_id == cmd_id)
        return bool(answer)

    if not _spin_for(rclpy, node, answered, deadline):
        raise _no_answer(f"{SPEED} (/rig/speed_status)", args)
    from rclpy.duration import Duration

    # The recorder has it too before we go (reliable writers: every matched reader acknowledged it).
    if not pub.wait_for_all_acked(Duration(seconds=max(1.0, deadline - time.monotonic()))):
        print(f"rotor-rig: {name}: not every subscriber acknowledged the command within --timeout "
              f"{args.timeout:g} s; a recorder may lack it", file=sys.stderr)
    s = answer[0]
    if not s.accepted:
        print(f"rotor-rig: {name} rejected: {s.reason}", file=sys.stderr)
        return EXIT_USAGE
    active = s.active_command or "idle"
    print(f"{name} accepted (id {cmd_id}): active {active}, setpoint {s.setpoint_rpm:g} rpm")
    return EXIT_OK
