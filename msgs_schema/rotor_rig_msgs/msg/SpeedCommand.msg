# A command to the speed controller. Fields a command does not use are ignored (leave them 0 / empty).
#
#   command     uses                                meaning
#   "goto"      target_rpm, rate_rpm_per_s          ramp from the present speed to target_rpm, then hold
#   "runup"     from_rpm, to_rpm, rate_rpm_per_s    go to from_rpm, then ramp up to to_rpm, then hold
#   "coastdown" from_rpm, to_rpm, rate_rpm_per_s    go to from_rpm, then ramp down to to_rpm, then hold
#   "dwell"     duration_s                          hold the present speed for duration_s, then keep holding
#   "profile"   profile                             run a segment profile from the present state
#   "estop"     (none)                              emergency stop: the fastest allowed deceleration to 0
#
# The answer comes on /rig/speed_status, with active_id = id when the command is taken up.
string command

float64 target_rpm        # [rpm]
float64 from_rpm          # [rpm]
float64 to_rpm            # [rpm]
float64 rate_rpm_per_s    # ramp rate, > 0 [rpm/s]; 0 means the configured default
float64 duration_s        # [s]

# Segment text, comma-separated: "hold:RPM:SECONDS" holds RPM for SECONDS, "ramp:RPM:RATE" ramps to RPM at
# RATE rpm/s, e.g. "hold:2500:20,ramp:6000:1000" (the syntax of rotor_rig.speed).
string profile

# Chosen by the sender, echoed in SpeedStatus.active_id (0: no id).
uint32 id
