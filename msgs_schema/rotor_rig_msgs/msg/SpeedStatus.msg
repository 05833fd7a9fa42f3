# The speed controller's answer to the latest SpeedCommand, and what it is running now.
#
# header.stamp is the time of the answer.
std_msgs/Header header

uint32 command_id         # id of the SpeedCommand this status answers (0: not an answer, a change of the
                          # active command, e.g. a ramp that ended)
uint32 active_id          # id of the command being run (0: none since start)
string active_command     # its command word ("goto", "runup", ..., "estop"), or "" when none
bool accepted             # whether the latest command received was accepted
string reason             # why it was rejected (one line naming the field and its valid range), else ""
float64 setpoint_rpm      # present setpoint [rpm]
