# One entry of a fault schedule (rotor_rig.faults.FaultEntry; "T:KEY=VALUE[/RAMP_S]" in the text form of
# --faults): from simulation time t_s the run-time fault key `key` steps to `value`, or ramps to it over
# ramp_s seconds from the value in force at t_s (a staircase of at most 1000 steps at least 1 ms apart).
float64 t_s               # simulation time the entry acts from [s]
string key                # a run-time fault key, e.g. "disk2.eccentricity", "rub.clearance", "stator.offset_x"
float64 value             # the key's new value, in its unit in the configuration (m, N, deg, N/m^1.5, -)
float64 ramp_s            # ramp time; 0 = a step [s]
