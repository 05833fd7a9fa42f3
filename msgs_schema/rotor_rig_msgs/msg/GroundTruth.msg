# Simulator-only quantities that no probe measures (for scoring condition-monitoring detectors).
#
# header.stamp is the simulation time of the state; header.frame_id is "rig" (see ProbeBlock.msg).
std_msgs/Header header

RubContact[] rub            # one per rub node
BearingState[] bearings     # one per bearing

# The fault parameters in force at the chunk's last sample (MODEL.md §16: what a fault schedule changes, see
# /rig/fault_schedule), and the stator's position then.
float64 stator_x_m                  # stator centre at the chunk's last sample: its rest offset, or where a
float64 stator_y_m                  # flexible stator has moved to [m]
float64 stator_offset_x_m           # stator.offset_x in force: the stator's rest position [m]
float64 stator_offset_y_m           # stator.offset_y in force [m]
float64 rub_clearance_m             # rub.clearance in force [m]
float64 rub_stiffness               # rub.stiffness in force (Hertz contact) [N/m^1.5]
float64 rub_friction                # rub.friction in force (Coulomb coefficient) [-]
int32[] unbalance_nodes             # FE node of each disk's unbalance (disk1, disk2)
float64[] unbalance_moment_kg_m     # its moment m e in force (eccentricity times the mass of unbalance.law) [kg m]
float64[] unbalance_phase_rad       # its angle at shaft phase 0, from +x towards +y, in force [rad]
float64[] preload_x_n               # static force on each journal in force, in the order of bearings[]: x [N]
float64[] preload_y_n               # y [N]
int32 crack_element                 # the cracked element (1-based; 0: no crack), fixed for the model
float64 crack_stiffness_loss        # crack.stiffness_loss in force (acts only with a crack) [-]
