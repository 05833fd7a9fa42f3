"""The rig topics a recording is read for, by name and ``pkg/msg/Type`` (as ``msgs_schema/README.md``
lists them; ``nodes/topics.py`` holds the same names with their ROS types and QoS, and a test keeps the two
in step)."""

from __future__ import annotations

__all__ = ["EVENTS", "FAULT_SCHEDULE", "GROUND_TRUTH", "KEYPHASOR", "PROBES", "SPEED", "STATS", "TYPES"]

PROBES = "/rig/probes"
KEYPHASOR = "/rig/keyphasor"
SPEED = "/rig/speed"
GROUND_TRUTH = "/rig/ground_truth"
STATS = "/rig/stats"
EVENTS = "/rig/diagnostics/events"
FAULT_SCHEDULE = "/rig/fault_schedule"

#: Topic name -> the message type the rig publishes on it; a bag's other types on these names are foreign.
TYPES: dict[str, str] = {
    PROBES: "rotor_rig_msgs/msg/ProbeBlock",
    KEYPHASOR: "sensor_msgs/msg/TimeReference",
    SPEED: "rotor_rig_msgs/msg/SpeedState",
    GROUND_TRUTH: "rotor_rig_msgs/msg/GroundTruth",
    STATS: "rotor_rig_msgs/msg/SimStats",
    EVENTS: "rotor_rig_msgs/msg/ConditionEvent",
    FAULT_SCHEDULE: "rotor_rig_msgs/msg/FaultSchedule",
}
