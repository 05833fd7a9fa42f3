# The simulator's answer to the latest FaultCommand (and, with command_id 0, its state at each (re)start).
#
# header.stamp is the simulation time of the answer (the end of the last published chunk).
std_msgs/Header header

uint32 command_id         # id of the FaultCommand this status answers (0: not an answer)
bool accepted             # whether that command was accepted
string reason             # why it was rejected (one line naming the key or field and its valid range), else ""
FaultEntry entry          # the entry as scheduled: entry.t_s is when it takes effect (its applied time)
float64 requested_s       # the time it asked for: at_s, or the published time plus fault_lead_s [s]
float64 late_s            # entry.t_s - requested_s when the integrator had already passed requested_s, else 0 [s]
