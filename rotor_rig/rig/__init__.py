"""The rig without ROS: the runner that produces the simulator node's chunks, and what one chunk puts out.

`RigRunner` (lookahead, trajectory splicing, ``stop_at_s``) and `chunk_outputs` serve the simulator node and
the offline scenario writer alike, so a scenario bag holds what the rig would have recorded.
"""

from .outputs import BearingState, FaultState, GroundTruth, RigOutputs, RubContact, SpeedState, chunk_outputs
from .runner import RigRunner, Splice
from .stats import RigStats
from .trajectory import SpeedTrajectory

__all__ = ["BearingState", "FaultState", "GroundTruth", "RigOutputs", "RigRunner", "RigStats", "RubContact",
           "Splice", "SpeedState", "SpeedTrajectory", "chunk_outputs"]
