"""SimulatorNode: steps a `Simulator` one chunk per tick and publishes the rig's measurements.

The node also owns the rig's `SpeedCommander` (the speed-command logic): commands on /rig/speed_command are
applied at the integrator's time and the new trajectory goes straight into the simulator, so the simulated
speed never depends on message timing. /rig/setpoint mirrors the commanded setpoint once per chunk.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from rclpy.node import Node
from rclpy.parameter import Parameter

from nodes import convert, topics
from nodes.spin import run_node
from rotor_rig.config import load_config
from rotor_rig.errors import RotorRigError
from rotor_rig.model import build_model
from rotor_rig.probes import ProbeBlock, default_probes, keyphasor_times
from rotor_rig.reduced_model import reduce_model
from rotor_rig.solver.simulator import Simulator
from rotor_rig.speed_command import CommandResult, SpeedCommander, SpeedLimits

MAX_CHUNKS_PER_TICK = 5  # catch-up limit, so a slow tick never starves the subscriptions


class SimulatorNode(Node):
    def __init__(self) -> None:
        super().__init__("rig_simulator")
        config_file = self.declare_parameter("config_file", "").value
        overrides = self.declare_parameter("overrides", Parameter.Type.STRING_ARRAY).value or []
        self.rtf = float(self.declare_parameter("real_time_factor", 1.0).value)
        self.chunk_s = float(self.declare_parameter("chunk_s", 0.01).value)
        start_rpm = float(self.declare_parameter("start_rpm", 3000.0).value)
        self.default_rate = float(self.declare_parameter("default_rate_rpm_per_s", 500.0).value)
        stats_period_s = float(self.declare_parameter("stats_period_s", 1.0).value)
        if not (self.rtf >= 0 and self.chunk_s > 0):
            raise ValueError(f"real_time_factor = {self.rtf} must be >= 0 and chunk_s = {self.chunk_s} > 0")
        self.cfg = load_config(config_file or None, list(overrides))
        self.probes = default_probes(self.cfg)
        self.commander = SpeedCommander(SpeedLimits.from_config(self.cfg), start_rpm, 0.0)
        self.sim = Simulator(reduce_model(build_model(self.cfg)), self.commander.profile_at(0.0))
        self.pub = {t.name: self.create_publisher(t.msgtype, t.name, t.qos) for t in
                    (topics.CLOCK, topics.PROBES, topics.KEYPHASOR, topics.SPEED, topics.SETPOINT,
                     topics.GROUND_TRUTH, topics.STATS, topics.SPEED_STATUS)}
        self.create_subscription(topics.SPEED_COMMAND.msgtype, topics.SPEED_COMMAND.name, self._on_command,
                                 topics.SPEED_COMMAND.qos)
        self.chunks = self.late = 0
        self._wall0 = time.monotonic()
        self._stats_mark = (self._wall0, self.sim.t_s)
        self._active = None
        self._status(CommandResult(True, "", self.commander.status(0.0)))
        period = self.chunk_s / self.rtf if self.rtf > 0 else 0.0
        self.timer = self.create_timer(period, self._tick)
        self.create_timer(stats_period_s, self._publish_stats)

    def _tick(self) -> None:
        for _ in range(MAX_CHUNKS_PER_TICK):
            if self.rtf > 0 and (self.chunks * self.chunk_s / self.rtf) > time.monotonic() - self._wall0:
                return  # not yet due
            try:
                self._step()
            except RotorRigError as e:
                self.get_logger().error(f"simulation stopped: {e}")
                self.timer.cancel()
                return
            if self.rtf == 0:
                return

    def _step(self) -> None:
        sim = self.sim
        chunk = sim.advance(self.chunk_s)
        self.chunks += 1
        if self.rtf > 0 and time.monotonic() - self._wall0 > self.chunks * self.chunk_s / self.rtf:
            self.late += 1
        if len(chunk.t_s) == 0:
            return
        t_end = sim.t_s
        self.pub[topics.PROBES.name].publish(convert.probe_block_msg(ProbeBlock.from_chunk(sim, chunk,
                                                                                          self.probes)))
        for t_kp in keyphasor_times(chunk):
            self.pub[topics.KEYPHASOR.name].publish(convert.keyphasor_msg(float(t_kp)))
        t_last = float(chunk.t_s[-1])
        status = self.commander.status(t_last)
        w = chunk.speed_rad_s
        accel = (w[-1] - w[-2]) * chunk.fs_hz if len(w) > 1 else 0.0
        self.pub[topics.SPEED.name].publish(convert.speed_state_msg(t_last, w[-1], accel, chunk.phase_rad[-1],
                                                                    status))
        prof = self.commander.profile
        self.pub[topics.SETPOINT.name].publish(convert.speed_state_msg(
            t_last, prof.omega(t_last), (prof.omega(t_last + 1e-3) - prof.omega(t_last)) / 1e-3,
            prof.phase(t_last), status))
        bxy = [[float(a[-1]) for a in sim.node_xy(chunk, n)] for n in self.cfg.bearing.nodes]
        self.pub[topics.GROUND_TRUTH.name].publish(convert.ground_truth_msg(
            t_last, self.cfg.rub.node, sim.contact(chunk), tuple(self.cfg.bearing.nodes),
            sim.eccentricity_ratios(chunk), np.asarray(bxy)))
        if (status.command_id, status.mode) != self._active:
            self._status(CommandResult(True, "", status))
        self.pub[topics.CLOCK.name].publish(convert.clock_msg(t_end))

    def _on_command(self, msg) -> None:
        t_apply = self.sim.integrator_t_s
        result = self.commander.apply(convert.speed_command_from_msg(msg, self.default_rate), t_apply)
        if result.accepted:
            self.sim.update_profile(self.commander.profile_at(t_apply))
        self.get_logger().info(f"command {msg.command} id {msg.id}: "
                               f"{'accepted' if result.accepted else 'rejected: ' + result.reason}")
        self._status(result)

    def _status(self, result: CommandResult) -> None:
        self._active = (result.active.command_id, result.active.mode)
        self.pub[topics.SPEED_STATUS.name].publish(
            convert.speed_status_msg(self.get_clock().now().to_msg(), result))

    def _publish_stats(self) -> None:
        now, t_sim = time.monotonic(), self.sim.t_s
        wall0, sim0 = self._stats_mark
        self._stats_mark = (now, t_sim)
        rtf = (t_sim - sim0) / (now - wall0) if now > wall0 else 0.0
        msg = convert.sim_stats_msg(self.get_clock().now().to_msg(), rtf, self.rtf, self.chunks, self.late,
                                    t_sim, self.sim.stats.steps)
        self.pub[topics.STATS.name].publish(msg)


def main(args: list[str] | None = None) -> int:
    return run_node(SimulatorNode, "rig_simulator", args)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
