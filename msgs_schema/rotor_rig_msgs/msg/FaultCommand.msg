# A live fault command to the simulator (rotor-rig cmd fault KEY=VALUE [--ramp S] [--at T]): from
# simulation time at_s on, the run-time fault key `key` steps to `value`, or ramps to it over ramp_s seconds
# from the value in force then. Build-time keys (stator.mass, stator.stiffness, stator.damping,
# crack.element, crack.angle_deg) and values outside the key's range are refused.
#
# The answer comes on /rig/fault_status with command_id = id; the schedule in force on /rig/fault_schedule.
string key                # a run-time fault key, e.g. "disk2.eccentricity"
float64 value             # its new value, in the key's unit in the configuration
float64 ramp_s            # ramp time, >= 0; 0 = a step [s]
float64 at_s              # simulation time to act from [s]; 0 or negative: as soon as possible, i.e. the
                          # simulator's published time plus its fault_lead_s (0.25 s)

# Chosen by the sender, echoed in FaultStatus.command_id (0: no id).
uint32 id
