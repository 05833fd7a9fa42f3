"""A rig recording read back, ROS-free: the one reader of rig bags (CDR decoded from the bag's own schemas)
into library objects, the summary of a ``rotor-rig run`` and the offline diagnosis of a recording.

* :mod:`.topics`: the rig topics the reader knows, by name and type;
* :mod:`.decode`: decoded CDR messages as library objects (`SpeedReading`, `EventMessage`,
  `ScheduleReading`, ...);
* :mod:`.reader`: `RigRecording`, `read_recording` (one pass) and `stream_recording` (constant memory);
* :mod:`.summary`: `run_summary`, what ``rotor-rig run`` reports about its bag;
* :mod:`.diagnosis`: `feed_order` and `diagnose_recording`, the live diagnostics node's inputs replayed.
"""

from .decode import EventMessage, ScheduleReading, SpeedReading, TruthReading
from .diagnosis import LIVE_KEYPHASOR_LATENCY_S, diagnose_recording, feed_order, monitor_config
from .reader import RigRecording, read_recording, recording_span_s, stream_recording
from .summary import run_summary

__all__ = [
    "LIVE_KEYPHASOR_LATENCY_S",
    "EventMessage",
    "RigRecording",
    "ScheduleReading",
    "SpeedReading",
    "TruthReading",
    "diagnose_recording",
    "feed_order",
    "monitor_config",
    "read_recording",
    "recording_span_s",
    "run_summary",
    "stream_recording",
]
