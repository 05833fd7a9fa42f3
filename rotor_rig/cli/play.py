"""``rotor-rig play BAG``: publish a recorded bag's messages again, with their timing (`nodes.player`).

rclpy and ``nodes`` are imported inside the command only: ``rotor_rig`` stays the ROS-free library.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from ..config import RigConfig
from ..errors import ConfigError
from ._common import EXIT_ERROR, EXIT_INTERRUPTED, EXIT_OK, check_domain


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = sub.add_parser("play", parents=[common],
                       help="play a rosbag2 MCAP bag back to its topics (any rosbag2-compatible bag)")
    p.add_argument("bag", type=Path,
                   help="the recording: a run directory (holding bag/), a bag directory or an .mcap file")
    p.add_argument("--rate", type=float, default=1.0, metavar="R", help="playback speed (default 1)")
    p.add_argument("--loop", action="store_true", help="start over at the end, until Ctrl-C")
    p.add_argument("--start-offset", type=float, default=0.0, metavar="S",
                   help="skip the first S seconds of the bag")
    p.add_argument("--topics", nargs="+", default=None, metavar="TOPIC", help="only these topics")
    p.add_argument("--clock", action="store_true",
                   help="publish /clock from the bag time (instead of replaying a recorded /clock)")
    p.add_argument("--wait", type=float, default=1.0, metavar="S",
                   help="wait up to S seconds for subscribers before the first message (default 1)")
    p.add_argument("--domain-id", type=int, default=None, metavar="N", help="ROS_DOMAIN_ID to play on")
    p.set_defaults(func=play_bag)


def play_bag(args: argparse.Namespace, cfg: RigConfig) -> int:
    """Publish the bag's messages again with their timing (`nodes.player.play`); exit 1 on a cut bag."""
    del cfg  # a bag carries its own data; --config/--set do not apply
    if not (math.isfinite(args.rate) and 0 < args.rate <= 1000):
        raise ConfigError("--rate", args.rate, "a playback speed in (0, 1000]")
    if not (math.isfinite(args.start_offset) and args.start_offset >= 0):
        raise ConfigError("--start-offset", args.start_offset, "a time >= 0 s")
    if not (math.isfinite(args.wait) and 0 <= args.wait <= 600):
        raise ConfigError("--wait", args.wait, "a time in [0, 600] s")
    if not args.bag.exists():
        raise ConfigError("BAG", str(args.bag), "an existing run directory, bag directory or .mcap file")
    from ..bag.reader import bag_time_range, resolve_bag

    bag = resolve_bag(args.bag)
    span = bag_time_range(bag)
    if span is not None and args.start_offset > (span[1] - span[0]) * 1e-9:
        raise ConfigError("--start-offset", args.start_offset,
                          f"a time in [0, {(span[1] - span[0]) * 1e-9:.9g}] s (the bag's duration)")
    if args.domain_id is not None:
        check_domain(args.domain_id, "a ROS domain id in [0, 232]")
        os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    os.environ.setdefault("ROS_LOG_DIR", str(Path(os.environ.get("TMPDIR", "/tmp")) / "rotor_rig_ros_logs"))

    import rclpy

    from nodes.player import play

    def warn(text: str) -> None:
        print(f"rotor-rig play: warning: {text}", file=sys.stderr)

    rclpy.init(args=[])
    try:
        result = play(str(bag), rate=args.rate, loop=args.loop, start_offset_s=args.start_offset,
                      topics=args.topics, clock=args.clock, warn=warn, wait_for_subscribers_s=args.wait)
    except KeyboardInterrupt:
        print("rotor-rig play: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        rclpy.try_shutdown()
    total = sum(result.sent.values())
    per_topic = ", ".join(f"{t} {n}" for t, n in sorted(result.sent.items()))
    loops = f" in {result.loops} loops" if result.loops > 1 else ""
    print(f"played {total} messages ({per_topic}){loops}")
    if result.error:
        print(f"rotor-rig play: {result.error}; stopped there", file=sys.stderr)
        return EXIT_ERROR
    return EXIT_OK
