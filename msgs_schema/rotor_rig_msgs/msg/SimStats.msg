# Simulator performance counters, cumulative since the last reset.
#
# header.stamp is simulation time, the time base of every other rig topic: the end of the last published
# chunk (= sim_time_s). wall_stamp is the wall-clock (ROS system) time the report was sent.
std_msgs/Header header
builtin_interfaces/Time wall_stamp  # wall-clock time of the report

float64 real_time_factor         # simulated seconds per wall-clock second over the last report period [-]
float64 target_real_time_factor  # the pace the simulator is asked to hold (0: as fast as possible) [-]
uint64 chunks                    # chunks simulated
uint64 late_chunks               # chunks finished after their wall-clock deadline
float64 sim_time_s               # simulation time [s]
uint64 solver_steps              # integrator steps taken
uint64 late_trajectories         # trajectories received after their start_s, applied from the next sample instant
bool paused                      # true while paused (service /rig/pause) or waiting for the initial trajectory
uint32 resets                    # /rig/reset calls served since the node started
string error                     # why the simulation stopped, with the simulation time (a divergence, say); "" while it runs
