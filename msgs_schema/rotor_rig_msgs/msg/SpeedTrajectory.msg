# The setpoint trajectory the simulator follows, published by the speed-command node on every change.
#
# A piecewise-linear speed in simulation time: knot i at t_s[i] with speed_rpm[i], linear in between, held
# after the last knot. It replaces the previous trajectory from start_s = t_s[0] on; before start_s the
# previous one stays in force, and speed_rpm[0] equals its speed at start_s (no speed step). The
# speed-command node sets start_s a little ahead of its present time (parameter lead_s) so that the
# simulator receives it before its integrator reaches start_s; the phase is the integral of the speed, kept
# continuous by the simulator.
#
# A trajectory with start_s = 0 and sequence 1 is the initial one: the simulator starts (and restarts after
# a reset) only on such a trajectory, at its first speed.
#
# header.stamp is the simulation time at which it was issued.
std_msgs/Header header

uint32 sequence           # 1, 2, ... per start of the speed-command node (and after each simulator reset)
uint32 command_id         # id of the SpeedCommand it carries out (0: the initial trajectory)
string command            # that command's word ("goto", "runup", ..., "estop"), "" for the initial one
string mode               # drive mode from start_s until mode_end_s: "idle", "hold", "ramp", "profile", "estop"
float64 mode_end_s        # when the command is done and the mode becomes "idle" [s]; inf while open-ended

float64 start_s           # = t_s[0] [s]
float64[] t_s             # knot times, strictly increasing, simulation time [s]
float64[] speed_rpm       # knot speeds [rpm]
