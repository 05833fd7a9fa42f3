# State of the drive (shaft speed and angle), as simulated.
#
# header.stamp is the time the state refers to; header.frame_id is "rig" (see ProbeBlock.msg).
std_msgs/Header header

float64 speed_rpm                 # shaft speed [rpm] (1 rpm = pi/30 rad/s)
float64 setpoint_rpm              # speed the controller is driving to at this instant [rpm]
float64 acceleration_rpm_per_s    # d(speed)/dt [rpm/s]
float64 phase_rad                 # shaft angle, wrapped to [0, 2*pi) [rad]; 0 at the keyphasor mark,
                                  # increasing from +x towards +y for positive speed

# What the drive is doing: "idle" (no command yet), "hold" (constant speed), "ramp" (linear ramp to a
# target), "profile" (running a segment profile), "estop" (emergency stop: decelerating to 0).
string mode

# The SpeedTrajectory in force (its sequence) and the simulation time from which the simulator applies it:
# its start_s, or later when it arrived after the integrator had passed start_s (it then runs delayed by the
# difference). With the recorded trajectories these reproduce the simulated speed exactly.
uint32 trajectory_sequence
float64 trajectory_applied_s      # [s]
