# Simulator-only quantities that no probe measures (for scoring condition-monitoring detectors).
#
# header.stamp is the simulation time of the state; header.frame_id is "rig" (see ProbeBlock.msg).
std_msgs/Header header

RubContact[] rub            # one per rub node
BearingState[] bearings     # one per bearing
