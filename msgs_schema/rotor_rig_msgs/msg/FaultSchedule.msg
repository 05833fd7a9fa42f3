# The fault schedule in force (rotor_rig.faults.FaultSchedule): the start schedule (--faults; the
# simulator's parameter faults or faults_file) plus every accepted live FaultCommand at its applied time.
# Published by the simulator when a run starts (and restarts after /rig/reset) and on each accepted
# command. The library, given these entries and the speed trajectories, reproduces the run bit for bit.
#
# header.stamp is the simulation time at which it was issued.
std_msgs/Header header

uint32 sequence           # 1 at the start of a run, +1 for each accepted live entry
uint32 resets             # /rig/reset calls the simulator had served (SimStats.resets): the run it belongs to
FaultEntry[] entries      # in time order (entries of equal time in the order they were given)
