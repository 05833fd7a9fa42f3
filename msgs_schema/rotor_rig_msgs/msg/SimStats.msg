# Simulator performance counters, cumulative since the last reset.
#
# header.stamp is the wall-clock (ROS system) time of the report.
std_msgs/Header header

float64 real_time_factor         # simulated seconds per wall-clock second over the last report period [-]
float64 target_real_time_factor  # the pace the simulator is asked to hold (0: as fast as possible) [-]
uint64 chunks                    # chunks simulated
uint64 late_chunks               # chunks finished after their wall-clock deadline
float64 sim_time_s               # simulation time [s]
uint64 solver_steps              # integrator steps taken
uint64 late_trajectories         # trajectories received after their start_s, applied from the next sample instant
bool paused                      # true while paused (service /rig/pause) or waiting for the initial trajectory
string error                     # why the simulation stopped (a divergence, say); "" while it runs
