"""SpeedCommandNode: the rig's speed controller, publishing the setpoint trajectory the simulator follows.

It wraps `rotor_rig.speed_command.SpeedCommander` and runs on simulation time (``use_sim_time`` true by
default; its time is the latest /clock). An accepted command is applied ``lead_s`` ahead of that time and
goes out as one `SpeedTrajectory`, which the simulator splices in when its integrator gets there: the
simulated speed then depends on the commands and their application times only, not on message timing.

When /clock runs backwards (the simulator was reset, or restarted) the controller starts over from its
initial trajectory.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from rclpy.node import Node
from rclpy.parameter import Parameter

from nodes import convert, topics
from nodes.spin import run_node
from rotor_rig.config import load_config
from rotor_rig.errors import ConfigError
from rotor_rig.rig import SpeedTrajectory
from rotor_rig.speed import Hold
from rotor_rig.speed_command import (
    CommandResult,
    SpeedCommand,
    SpeedCommander,
    SpeedLimits,
    excerpt,
    parse_profile,
)


class SpeedCommandNode(Node):
    """Parameters: ``config_file``, ``overrides`` (for the rig's speed limits), ``start_rpm`` or ``profile``
    (the initial trajectory; or ``profile_file``, a file holding that text, for profiles too long for a
    command line), ``default_rate_rpm_per_s``, ``max_rate_rpm_per_s``, ``lead_s``."""

    def __init__(self) -> None:
        super().__init__("rig_speed_command",
                         parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        config_file = self.declare_parameter("config_file", "").value
        overrides = self.declare_parameter("overrides", Parameter.Type.STRING_ARRAY).value or []
        self.start_rpm = float(self.declare_parameter("start_rpm", 3000.0).value)
        self.profile_text = str(self.declare_parameter("profile", "").value)
        profile_file = str(self.declare_parameter("profile_file", "").value)
        if profile_file:
            if self.profile_text:
                raise ConfigError("profile_file", profile_file, "either profile or profile_file, not both")
            try:
                self.profile_text = Path(profile_file).read_text(encoding="utf-8").strip()
            except OSError as e:
                raise ConfigError("profile_file", profile_file, f"a readable file ({e.strerror})") from None
        self.default_rate = float(self.declare_parameter("default_rate_rpm_per_s", 500.0).value)
        max_rate = float(self.declare_parameter("max_rate_rpm_per_s", 2000.0).value)
        self.lead_s = float(self.declare_parameter("lead_s", 0.25).value)
        if not (math.isfinite(self.lead_s) and 0 <= self.lead_s <= 10):
            raise ConfigError("lead_s", self.lead_s, "a lead time in [0, 10] s")
        cfg = load_config(config_file or None, list(overrides))
        self.limits = SpeedLimits.from_config(cfg, max_rate_rpm_per_s=max_rate)
        if not (math.isfinite(self.default_rate) and 0 < self.default_rate <= self.limits.max_rate_rpm_per_s):
            raise ConfigError("default_rate_rpm_per_s", self.default_rate,
                              f"a ramp rate in (0, {self.limits.max_rate_rpm_per_s:g}] rpm/s")
        parse_profile(self.profile_text) if self.profile_text else None  # bad text: exit 2 with the reason
        self.pub_traj = self.create_publisher(topics.SPEED_TRAJECTORY.msgtype, topics.SPEED_TRAJECTORY.name,
                                              topics.SPEED_TRAJECTORY.qos)
        self.pub_status = self.create_publisher(topics.SPEED_STATUS.msgtype, topics.SPEED_STATUS.name,
                                                topics.SPEED_STATUS.qos)
        self.create_subscription(topics.SPEED_COMMAND.msgtype, topics.SPEED_COMMAND.name, self._on_command,
                                 topics.SPEED_COMMAND.qos)
        self.create_subscription(topics.CLOCK.msgtype, topics.CLOCK.name, self._on_clock, topics.CLOCK.qos)
        self._start()

    def _start(self) -> None:
        """(Re)start from t = 0: the ``profile`` parameter run as a command with id 0, or a hold at start_rpm.

        The run starts at the profile's first speed: a leading hold's, else (a leading ramp) ``start_rpm``.
        """
        text = self.profile_text
        first = parse_profile(text)[0] if text else None
        start = first.speed_rpm if isinstance(first, Hold) else self.start_rpm
        lim = self.limits
        if not (math.isfinite(start) and lim.min_rpm <= start <= lim.max_rpm):
            raise ConfigError("start_rpm" if first is None or not isinstance(first, Hold) else "profile",
                              excerpt(text) or start,
                              f"a start speed in [{lim.min_rpm:g}, {lim.max_rpm:g}] rpm")
        self.commander = SpeedCommander(lim, start, 0.0)
        if text:
            result = self.commander.apply(SpeedCommand("profile", profile=text), 0.0)
            if not result.accepted:
                raise ConfigError("profile", excerpt(text), result.reason)
        self.sequence = 0
        self.t_clock = 0.0
        self._active: tuple[int, str] | None = None
        self._publish_trajectory(0.0, "profile" if text else "", 0)
        self._status(CommandResult(True, "", self.commander.status(0.0)))

    def _on_clock(self, msg) -> None:
        t = convert.clock_from_msg(msg)
        if t < self.t_clock:
            self.get_logger().info(f"/clock went back from {self.t_clock:.3f} s to {t:.3f} s: restarting")
            self._start()
        self.t_clock = t
        status = self.commander.status(t)
        if (status.command_id, status.mode) != self._active:
            self._status(CommandResult(True, "", status))

    def _on_command(self, msg) -> None:
        t_apply = max(self.t_clock + self.lead_s, self.commander.last_command_s)
        result = self.commander.apply(convert.speed_command_from_msg(msg, self.default_rate), t_apply)
        self.get_logger().info(f"command {msg.command!r} id {msg.id} at t = {t_apply:.3f} s: "
                               f"{'accepted' if result.accepted else 'rejected: ' + result.reason}")
        if result.accepted:
            self._publish_trajectory(t_apply, msg.command, int(msg.id))
        self._status(result, int(msg.id))

    def _publish_trajectory(self, t_apply: float, command: str, command_id: int) -> None:
        self.sequence += 1
        knots_t, knots_rpm = self.commander.knots_from(t_apply)
        mode, mode_end_s = self.commander.mode_until(t_apply)
        traj = SpeedTrajectory(self.sequence, tuple(knots_t), tuple(knots_rpm), mode, mode_end_s, command_id,
                               command, self.t_clock)
        self.pub_traj.publish(convert.speed_trajectory_to_msg(traj))

    def _status(self, result: CommandResult, answer_to: int = 0) -> None:
        self._active = (result.active.command_id, result.active.mode)
        stamp = self.get_clock().now().to_msg()
        self.pub_status.publish(convert.speed_status_to_msg(stamp, result, answer_to))


def main(args: list[str] | None = None) -> int:
    return run_node(SpeedCommandNode, "rig_speed_command", args)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
