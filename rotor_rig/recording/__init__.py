"""A rig recording read back, ROS-free: the one reader of rig bags (CDR decoded from the bag's own schemas)
into library objects, the summary of a ``rotor-rig run`` and the offline diagnosis of a recording.

* :mod:`.topics`: the rig topics the reader knows, by name and type;
* :mod:`.decode`: decoded CDR messages as library objects (`SpeedReading`, `EventMessage`,
  `ScheduleReading`, ...);
* :mod:`.reader`: `RigRecording`, `read_recording` (one pass) and `stream_recording` (constant memory);
* :mod:`.summary`: `run_summary`, what ``rotor-rig run`` reports about its bag;
* :mod:`.diagnosis`: `feed_order` and `diagnose_recording`, the live diagnostics node's inputs replayed;
* :mod:`.signals`: `open_recording` (also ``rotor_rig.recording.open``), a recording as plain arrays for an
  offline detector (`ProbeSignals`), the ground truth apart (`TruthSeries`).
"""

from .decode import EventMessage, ScheduleReading, SpeedReading, TruthReading
from .diagnosis import LIVE_KEYPHASOR_LATENCY_S, diagnose_recording, feed_order, monitor_config
from .reader import (
    RigRecording,
    read_recording,
    recorded_events,
    recording_span_s,
    schedule_in_force,
    stream_recording,
)
from .signals import ProbeSignals, TruthSeries, design_config, open_recording
from .signals import open_recording as open  # the name the API promises (shadows the builtin here only)
from .summary import run_summary

__all__ = [
    "LIVE_KEYPHASOR_LATENCY_S",
    "EventMessage",
    "ProbeSignals",
    "RigRecording",
    "ScheduleReading",
    "SpeedReading",
    "TruthReading",
    "TruthSeries",
    "design_config",
    "diagnose_recording",
    "feed_order",
    "monitor_config",
    "open",
    "open_recording",
    "read_recording",
    "recorded_events",
    "recording_span_s",
    "run_summary",
    "schedule_in_force",
    "stream_recording",
]
