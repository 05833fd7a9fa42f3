"""DiagnosticsNode: the rig's condition monitor, `rotor_rig.diagnostics.Monitor` over the measured topics.

It subscribes to /rig/probes, /rig/keyphasor and /rig/speed (never /rig/ground_truth), feeds every message
to one `Monitor` as it arrives (settings: `rotor_rig.recording.monitor_config`), and publishes

- ``/rig/diagnostics/features``: one `RevolutionFeatures` per analysed revolution;
- ``/rig/diagnostics/events``: a `ConditionEvent` at each onset (``active`` true) and clear;
- ``/diagnostics``: a DiagnosticArray of `Monitor.status` (one status per plane and condition), every
  ``diagnostics_period_s`` of the data's time (simulation time, so a paused rig publishes none), and at
  once when an event opens or closes.

Every time in its outputs is the data's clock (the monitor's), so a recorded run diagnosed offline
(`rotor_rig.recording.diagnose_recording`, ``rotor-rig diagnose``) gives the same features and events.
Parameters: ``config_file`` and ``overrides`` (``section.key=value``, as ``--set``): the rig configuration
the monitor's levels and stator gap come from; ``diagnostics_period_s`` (1.0). After a simulator reset
(a probe block at sample 0 again) the monitor starts over.
"""

from __future__ import annotations

import math
import sys
import time
from collections import deque
from dataclasses import replace

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile

from nodes import convert, topics
from nodes.spin import run_node
from rotor_rig.config import load_config
from rotor_rig.diagnostics import Features, Monitor
from rotor_rig.errors import ConfigError
from rotor_rig.recording import monitor_config

SUBSCRIBER_DEPTH = 1000  # deep reader queues: a busy monitor must not lose blocks (a gap is a sensor fault)
# Revolutions' features the monitor keeps (`Monitor.features`). The node publishes each revolution's as it is
# analysed and never reads them back, so it keeps few: the library's default (100 000, for offline use) at
# ~4 kB a revolution (8 channels) grew the node by ~12 MiB per minute at 3000 rpm until the cap, ~0.4 GiB.
LIVE_HISTORY = 100
# Probe blocks wait for the keyphasor pulse after them; once no pulse has come for HOLD_S (s, wall time) the
# pulses are taken as stopped and a block held that long goes in without its pulse. Checked every
# HOLD_CHECK_S; at most MAX_HELD blocks wait (a reader queue's worth), the oldest go in beyond that.
HOLD_S = 1.0
HOLD_CHECK_S = 0.1
MAX_HELD = SUBSCRIBER_DEPTH


class DiagnosticsNode(Node):
    """See the module docstring."""

    def __init__(self) -> None:
        super().__init__("rig_diagnostics",
                         parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        config_file = self.declare_parameter("config_file", "").value
        overrides = self.declare_parameter("overrides", Parameter.Type.STRING_ARRAY).value or []
        self.period_s = float(self.declare_parameter("diagnostics_period_s", 1.0).value)
        if not (math.isfinite(self.period_s) and self.period_s > 0):
            raise ConfigError("diagnostics_period_s", self.period_s, "a period > 0 s (simulation time)")
        cfg = load_config(config_file or None, list(overrides))
        self.monitor = Monitor(replace(monitor_config(cfg), history=LIVE_HISTORY))
        self.details: dict[tuple[str, str], str] = {}  # (probe, condition) -> detail of the open event
        self.t_data = -math.inf  # latest data time seen (s)
        self.next_status_s: float | None = None
        self.n_features = self.n_events = 0
        self.pub = {t.name: self.create_publisher(t.msgtype, t.name, t.qos)
                    for t in (topics.DIAGNOSTICS, topics.FEATURES, topics.EVENTS)}
        for t, cb in ((topics.PROBES, self._on_probes), (topics.KEYPHASOR, self._on_keyphasor),
                      (topics.SPEED, self._on_speed)):
            qos = QoSProfile(depth=max(t.qos.depth, SUBSCRIBER_DEPTH), durability=t.qos.durability)
            self.create_subscription(t.msgtype, t.name, cb, qos)
        # Probe blocks wait for the keyphasor stream (see `_release`); pulses and speeds go in at once.
        self.held: deque[tuple[float, float, object]] = deque()  # (block end t, wall time received, block)
        self.t_keyphasor = -math.inf  # latest pulse received (s, data time)
        self.wall_keyphasor = time.monotonic()  # when it was received (s, wall time)
        # A wall-clock timer: the node runs on simulation time, which stands still while the rig is paused.
        self.create_timer(HOLD_CHECK_S, self._release, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info("monitoring /rig/probes, /rig/keyphasor and /rig/speed")

    def _on_probes(self, msg) -> None:
        block = convert.probe_block_from_msg(msg)
        if block.first_sample_index == 0 and self.t_data > 0:  # the simulator was reset: start over
            self.held.clear()
            self.t_keyphasor = -math.inf
            self.get_logger().info(f"probe blocks restarted at sample 0 after t = {self.t_data:.3f} s: "
                                   "restarting the monitor")
            self.monitor = Monitor(self.monitor.config)
            self.details, self.next_status_s = {}, None
            self.t_data = -math.inf
        t_end = (block.first_sample_index + block.n_samples) / block.fs_hz
        self.held.append((t_end, time.monotonic(), block))
        self._release()

    def _on_keyphasor(self, msg) -> None:
        t = convert.keyphasor_from_msg(msg)
        self.t_keyphasor = max(self.t_keyphasor, t)
        self.wall_keyphasor = time.monotonic()
        self._after(self.monitor.feed_keyphasor(t), None)
        self._release()

    def _release(self) -> None:
        """Feed the held probe blocks the keyphasor stream has caught up with.

        The topics reach the node through separate readers: behind a backlog (a busy host, a fast-forward)
        the blocks can run seconds of data ahead of the pulses, and the monitor would declare every pulse
        it has not seen yet missing (a false sensor fault). A block is fed once a pulse after its end has
        arrived. While pulses keep coming it waits however far behind they are (a reader seconds late);
        once none has come for HOLD_S, a block held that long goes in without (a stopped machine, a real
        loss of the pulse), and the monitor judges the pulse missing.
        """
        now = time.monotonic()
        pulses_stopped = now - self.wall_keyphasor >= HOLD_S
        while self.held:
            t_end, t_wall, block = self.held[0]
            if not (t_end <= self.t_keyphasor or (pulses_stopped and now - t_wall >= HOLD_S)
                    or len(self.held) > MAX_HELD):
                break
            self.held.popleft()
            self._after(self.monitor.feed_block(block), t_end)

    def _on_speed(self, msg) -> None:
        t = convert.stamp_s(msg.header.stamp)
        self._after(self.monitor.feed_speed(t, msg.speed_rpm), None)

    def _after(self, features: list[Features], t_s: float | None) -> None:
        """Publish what one input produced: its revolutions' features, new events, the status when due.

        ``t_s``: the end of a fed probe block, which alone advances the status clock. Blocks go in in order
        (`_release`), while pulses and speeds come through readers of their own, possibly seconds ahead:
        the status is stamped by the data analysed, not by the latest message of any kind.
        """
        if t_s is not None:
            self.t_data = max(self.t_data, t_s)
        if self.t_data == -math.inf:
            return  # nothing analysed yet: no status to stamp
        for f in features:
            self.pub[topics.FEATURES.name].publish(convert.revolution_features_to_msg(f))
            self.n_features += 1
        changed = self.monitor.take_changes()
        for e, active in changed:
            self.pub[topics.EVENTS.name].publish(convert.condition_event_to_msg(e, active))
            self.n_events += 1
            where = (e.probe, e.condition)
            if active and e.active:
                self.details[where] = e.detail
            elif not active:
                self.details.pop(where, None)
            self.get_logger().info(f"{e.condition} at {e.probe}: "
                                   + (f"onset {e.onset_s:.4f} s ({e.detail})" if active
                                      else f"cleared {e.clear_s:.4f} s"))
        if self.next_status_s is None:
            self.next_status_s = math.floor(self.t_data / self.period_s) * self.period_s + self.period_s
        if changed or self.t_data >= self.next_status_s:
            self.pub[topics.DIAGNOSTICS.name].publish(
                convert.diagnostic_array_to_msg(self.t_data, self.monitor.status(), self.details))
            if self.t_data >= self.next_status_s:
                self.next_status_s = (math.floor(self.t_data / self.period_s) + 1) * self.period_s

    def close(self) -> None:
        self.get_logger().info(f"published {self.n_features} revolutions' features and {self.n_events} "
                               "event messages")


def main(args: list[str] | None = None) -> int:
    return run_node(DiagnosticsNode, "rig_diagnostics", args)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
