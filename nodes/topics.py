"""The rig's topics and their QoS, as in the topic contract of msgs_schema/README.md."""

from __future__ import annotations

from dataclasses import dataclass

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from rotor_rig_msgs.msg import (
    ConditionEvent,
    FaultCommand,
    FaultSchedule,
    FaultStatus,
    GroundTruth,
    ProbeBlock,
    RevolutionFeatures,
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


# The streams a recorder and the diagnostics must not lose: 10 s at real time, 2 s at 5x. A reliable keep-last
# writer drops the oldest sample a reader has not acknowledged, so the depth is how long a reader may lag.
DEEP = 1000

CLOCK = Topic("/clock", Clock, "rosgraph_msgs/msg/Clock", _qos(DEEP))
PROBES = Topic("/rig/probes", ProbeBlock, "rotor_rig_msgs/msg/ProbeBlock", _qos(DEEP))
KEYPHASOR = Topic("/rig/keyphasor", TimeReference, "sensor_msgs/msg/TimeReference", _qos(DEEP))
SPEED = Topic("/rig/speed", SpeedState, "rotor_rig_msgs/msg/SpeedState", _qos(DEEP))
SPEED_COMMAND = Topic("/rig/speed_command", SpeedCommand, "rotor_rig_msgs/msg/SpeedCommand", _qos(10))
SPEED_STATUS = Topic("/rig/speed_status", SpeedStatus, "rotor_rig_msgs/msg/SpeedStatus", _qos(1, True))
SPEED_TRAJECTORY = Topic("/rig/speed_trajectory", SpeedTrajectory, "rotor_rig_msgs/msg/SpeedTrajectory",
                         _qos(1, True))
GROUND_TRUTH = Topic("/rig/ground_truth", GroundTruth, "rotor_rig_msgs/msg/GroundTruth", _qos(DEEP))
STATS = Topic("/rig/stats", SimStats, "rotor_rig_msgs/msg/SimStats", _qos(10))
FAULT_COMMAND = Topic("/rig/fault_command", FaultCommand, "rotor_rig_msgs/msg/FaultCommand", _qos(10))
FAULT_STATUS = Topic("/rig/fault_status", FaultStatus, "rotor_rig_msgs/msg/FaultStatus", _qos(1, True))
# Latched, and each message the whole schedule: the last one, which a late reader gets, is all it needs.
FAULT_SCHEDULE = Topic("/rig/fault_schedule", FaultSchedule, "rotor_rig_msgs/msg/FaultSchedule",
                       _qos(1, True))

DIAGNOSTICS = Topic("/diagnostics", DiagnosticArray, "diagnostic_msgs/msg/DiagnosticArray", _qos(10))
FEATURES = Topic("/rig/diagnostics/features", RevolutionFeatures, "rotor_rig_msgs/msg/RevolutionFeatures",
                 _qos(100))
EVENTS = Topic("/rig/diagnostics/events", ConditionEvent, "rotor_rig_msgs/msg/ConditionEvent", _qos(100))

#: What the recorder stores by default: every rig topic, commands and the diagnostics' outputs included.
RECORDED = (CLOCK, PROBES, KEYPHASOR, SPEED, SPEED_COMMAND, SPEED_TRAJECTORY, SPEED_STATUS, GROUND_TRUTH,
            STATS, FAULT_COMMAND, FAULT_STATUS, FAULT_SCHEDULE, DIAGNOSTICS, FEATURES, EVENTS)
