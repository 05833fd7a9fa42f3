"""The rig's topics and their QoS, as in the topic contract of msgs_schema/README.md."""

from __future__ import annotations

from dataclasses import dataclass

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from rotor_rig_msgs.msg import (
    GroundTruth,
    ProbeBlock,
    SimStats,
    SpeedCommand,
    SpeedState,
    SpeedStatus,
    SpeedTrajectory,
)
from sensor_msgs.msg import TimeReference

from rotor_rig.bag import QosProfile


def _qos(depth: int, transient_local: bool = False) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if transient_local
                      else DurabilityPolicy.VOLATILE)


@dataclass(frozen=True)
class Topic:
    name: str
    msgtype: type
    type_name: str  # pkg/msg/Type
    qos: QoSProfile

    def bag_qos(self) -> QosProfile:
        """The offered QoS as the bag writer records it."""
        transient = self.qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
        return QosProfile(history="keep_last", depth=self.qos.depth, reliability="reliable",
                          durability="transient_local" if transient else "volatile")


CLOCK = Topic("/clock", Clock, "rosgraph_msgs/msg/Clock", _qos(1))
PROBES = Topic("/rig/probes", ProbeBlock, "rotor_rig_msgs/msg/ProbeBlock", _qos(100))
KEYPHASOR = Topic("/rig/keyphasor", TimeReference, "sensor_msgs/msg/TimeReference", _qos(100))
SPEED = Topic("/rig/speed", SpeedState, "rotor_rig_msgs/msg/SpeedState", _qos(10))
SPEED_COMMAND = Topic("/rig/speed_command", SpeedCommand, "rotor_rig_msgs/msg/SpeedCommand", _qos(10))
SPEED_STATUS = Topic("/rig/speed_status", SpeedStatus, "rotor_rig_msgs/msg/SpeedStatus", _qos(1, True))
SPEED_TRAJECTORY = Topic("/rig/speed_trajectory", SpeedTrajectory, "rotor_rig_msgs/msg/SpeedTrajectory",
                         _qos(1, True))
GROUND_TRUTH = Topic("/rig/ground_truth", GroundTruth, "rotor_rig_msgs/msg/GroundTruth", _qos(10))
STATS = Topic("/rig/stats", SimStats, "rotor_rig_msgs/msg/SimStats", _qos(10))

DIAGNOSTICS = Topic("/diagnostics", DiagnosticArray, "diagnostic_msgs/msg/DiagnosticArray", _qos(10))

#: What the recorder stores by default: every rig topic, commands included (/diagnostics once it runs).
RECORDED = (CLOCK, PROBES, KEYPHASOR, SPEED, SPEED_COMMAND, SPEED_TRAJECTORY, SPEED_STATUS, GROUND_TRUTH,
            STATS)
