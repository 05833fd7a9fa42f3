"""``rotor-rig cmd fault KEY=VALUE [--ramp S] [--at T]``: one live fault command to a running rig, and its
answer.

The command goes out on /rig/fault_command; the simulator checks it (a run-time key, a value in the key's
range: `rotor_rig.rig.live_faults.request_fault`), schedules it at ``--at`` or, without, a lead ahead of
its present time, and answers on /rig/fault_status. Like the speed commands of `rotor_rig.cli.rig.cmd`, it
is sent once the simulator and a recorder the graph knows have matched it, so the bag holds it; the bag's
/rig/fault_schedule holds the schedule in force either way.
"""

from __future__ import annotations

import argparse
import math
import random
import sys
import time
from typing import TYPE_CHECKING, Any

from ...config import RigConfig, parse_override
from ...errors import ConfigError
from .._common import EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, check_domain
from .cmd import _no_answer, _spin_for, command_matched
from .ros import SIMULATOR, ros_init

if TYPE_CHECKING:
    from ...rig.live_faults import FaultRequest

ASSIGNMENT_HELP = "a fault 'KEY=VALUE', e.g. disk2.eccentricity=1e-3 or rub.clearance=0.3e-3"


def fault_request(assignment: str, ramp_s: float, at_s: float, command_id: int = 0) -> FaultRequest:
    """The request of ``cmd fault`` from its arguments, checked for form only (the simulator checks the key
    and its range against the rig's configuration)."""
    from ...rig.live_faults import FaultRequest  # the solver's imports (numba) only when a command is sent

    try:
        key, value = parse_override(assignment)
    except ConfigError:
        raise ConfigError("KEY=VALUE", assignment, ASSIGNMENT_HELP) from None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(key, value, "a finite number (a fault value)")
    if not (math.isfinite(ramp_s) and ramp_s >= 0):
        raise ConfigError("--ramp", ramp_s, "a ramp time >= 0 s (0: a step)")
    if not math.isfinite(at_s):
        raise ConfigError("--at", at_s, "a simulation time (s); 0 or less: as soon as possible")
    return FaultRequest(key=key, value=float(value), ramp_s=float(ramp_s), at_s=float(at_s), id=command_id)


def send_fault_command(args: argparse.Namespace, cfg: RigConfig) -> int:  # noqa: ARG001
    """Send the fault command, print the simulator's answer (module docstring)."""
    check_domain(args.domain_id)
    if not (math.isfinite(args.timeout) and args.timeout > 0):
        raise ConfigError("--timeout", args.timeout, "a time > 0 (s)")
    request = fault_request(args.assignment, args.ramp, args.at,
                            random.SystemRandom().randint(1, 2**32 - 1))
    rclpy = ros_init(args.domain_id)
    node = rclpy.create_node(f"rotor_rig_cmd_{random.SystemRandom().randrange(16**6):06x}")
    try:
        return _send(rclpy, node, args, request)
    except KeyboardInterrupt:
        print("rotor-rig: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def _send(rclpy: Any, node: Any, args: argparse.Namespace, request: FaultRequest) -> int:
    from rclpy.duration import Duration
    from rclpy.qos import QoSProfile

    from nodes import convert, topics

    st, ct = topics.FAULT_STATUS, topics.FAULT_COMMAND
    statuses: list[Any] = []
    node.create_subscription(st.msgtype, st.name, statuses.append,
                             QoSProfile(depth=50, durability=st.qos.durability))
    pub = node.create_publisher(ct.msgtype, ct.name, ct.qos)
    deadline = time.monotonic() + args.timeout
    # As a speed command waits: the simulator and a recorder the graph knows have matched it.
    matched = command_matched(node, pub, ct.name, statuses)
    if not _spin_for(rclpy, node, matched, deadline):
        raise _no_answer(f"{SIMULATOR} ({ct.name}, {st.name})", args)
    n_before = len(statuses)
    pub.publish(convert.fault_command_to_msg(request))
    answer: list[Any] = []

    def answered() -> bool:
        answer.extend(s for s in statuses[n_before:] if s.command_id == request.id)
        return bool(answer)

    if not _spin_for(rclpy, node, answered, deadline):
        raise _no_answer(f"{SIMULATOR} ({st.name})", args)
    if not pub.wait_for_all_acked(Duration(seconds=max(1.0, deadline - time.monotonic()))):
        print(f"rotor-rig: fault: not every subscriber acknowledged the command within --timeout "
              f"{args.timeout:g} s; a recorder may lack it", file=sys.stderr)
    a = convert.fault_status_from_msg(answer[0])
    if not a.accepted:
        print(f"rotor-rig: fault rejected: {a.reason}", file=sys.stderr)
        return EXIT_USAGE
    e = a.entry
    ramp = f" over {e.ramp_s:g} s" if e.ramp_s > 0 else ""
    late = f" ({a.late_s:.4f} s late: asked for {a.requested_s:.4f} s)" if a.late_s > 0 else ""
    print(f"fault accepted (id {request.id}): {e.key} = {e.value:g}{ramp} from t = {e.t_s:.4f} s{late}")
    return EXIT_OK
