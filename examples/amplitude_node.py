"""An example detector node: a 1X amplitude threshold at one probe, published as ConditionEvents.

Each revolution (between two keyphasor pulses) it takes the 1X amplitude of one probe channel; above
``threshold_m`` for ``n_on`` revolutions running it raises the condition (an event with ``active`` true,
stamped at the first of those revolutions), and clears it after ``n_off`` revolutions below. Run it in the
rig and score what it found::

    rotor-rig run --profile hold:3000:2,ramp:4500:500,hold:4500:3 --out recordings/amp \\
        --node "python examples/amplitude_node.py --ros-args -p threshold_m:=2e-4"
    rotor-rig score recordings/amp --from-bag

It publishes on /rig/diagnostics/events, which the rig's recorder records (run without
--live-diagnostics, so that the rig's own monitor publishes nothing there); ``events_topic`` moves it
(then ``rotor-rig run --events-topic T`` records it and ``rotor-rig score --from-bag --events-topic T``
scores it).
"""

from __future__ import annotations

import math
import sys

import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rotor_rig_msgs.msg import ConditionEvent, ProbeBlock
from sensor_msgs.msg import TimeReference


def _stamp(msg, t_s: float) -> None:
    msg.header.stamp.sec, ns = divmod(round(t_s * 1e9), 1_000_000_000)
    msg.header.stamp.nanosec = ns


class AmplitudeNode(Node):
    def __init__(self) -> None:
        super().__init__("amplitude_detector")
        self.channel = self.declare_parameter("channel", "disk2_x").value
        self.threshold = float(self.declare_parameter("threshold_m", 2e-4).value)
        self.condition = self.declare_parameter("condition", "rub").value
        self.n_on = int(self.declare_parameter("n_on", 3).value)
        self.n_off = int(self.declare_parameter("n_off", 5).value)
        topic = self.declare_parameter("events_topic", "/rig/diagnostics/events").value
        self.pub = self.create_publisher(ConditionEvent, topic, QoSProfile(depth=100))
        deep = QoSProfile(depth=1000)
        self.create_subscription(ProbeBlock, "/rig/probes", self.on_block, deep)
        self.create_subscription(TimeReference, "/rig/keyphasor", self.on_pulse, deep)
        self.fs, self.k0, self.samples = 0.0, 0, np.empty(0)  # samples of the channel from index k0
        self.pulses: list[float] = []
        self.above = self.below = 0
        self.onset: float | None = None
        self.first_above = 0.0

    def on_block(self, msg: ProbeBlock) -> None:
        if self.channel not in msg.channel_names:
            return
        i = list(msg.channel_names).index(self.channel)
        n = msg.samples_per_channel
        x = np.asarray(msg.data[i * n:(i + 1) * n], dtype=float)
        if self.fs == 0.0 or msg.first_sample_index != self.k0 + len(self.samples):
            # The first block, or one after a gap: start over.
            self.fs, self.k0, self.samples = msg.sample_rate_hz, msg.first_sample_index, x
        else:
            self.samples = np.concatenate([self.samples, x])[-int(10 * self.fs):]  # no pulses: keep 10 s
            self.k0 = msg.first_sample_index + n - len(self.samples)
        self.revolutions()

    def on_pulse(self, msg: TimeReference) -> None:
        self.pulses.append(msg.time_ref.sec + 1e-9 * msg.time_ref.nanosec)
        self.revolutions()

    def revolutions(self) -> None:
        """Judge every revolution whose samples are all in."""
        while len(self.pulses) >= 2 and self.fs:
            t0, t1 = self.pulses[0], self.pulses[1]
            a, b = math.ceil(t0 * self.fs) - self.k0, math.ceil(t1 * self.fs) - self.k0
            if b > len(self.samples):
                return  # the samples are not in yet
            self.pulses.pop(0)
            if a < 0:
                continue  # before the samples we hold
            t = (self.k0 + np.arange(a, b)) / self.fs
            amp = abs(2 * np.mean(self.samples[a:b] * np.exp(-2j * np.pi * (t - t0) / (t1 - t0))))
            self.judge(amp, t0, t1)
            self.samples, self.k0 = self.samples[a:], self.k0 + a

    def judge(self, amp: float, t0: float, t1: float) -> None:
        if amp > self.threshold:
            self.above, self.below = self.above + 1, 0
            if self.above == 1:
                self.first_above = t0
            if self.onset is None and self.above >= self.n_on:
                self.onset = self.first_above
                self.publish(True, amp, t0)
        else:
            self.above, self.below = 0, self.below + 1
            if self.onset is not None and self.below >= self.n_off:
                self.publish(False, amp, t1)
                self.onset = None

    def publish(self, active: bool, amp: float, t_s: float) -> None:
        e = ConditionEvent(condition=self.condition, probe=self.channel.rsplit("_", 1)[0], onset_s=self.onset,
                           clear_s=math.nan if active else t_s, order=1.0, revolution=-1, value=amp,
                           detail=f"1X {amp * 1e6:.0f} um over {self.threshold * 1e6:.0f} um", active=active)
        _stamp(e, self.onset if active else t_s)
        self.pub.publish(e)
        self.get_logger().info(f"{self.condition} {'raised' if active else 'cleared'} at {t_s:.3f} s")


def main() -> int:
    rclpy.init(args=sys.argv)  # --ros-args -p name:=value set the parameters
    node = AmplitudeNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
