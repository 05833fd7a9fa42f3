# Journal state in one oil-film bearing.
int32 node                  # FE node of the bearing (1-based)
float64 eccentricity_ratio  # journal eccentricity over radial clearance, in [0, 1) [-]
float64 x_m                 # journal centre displacement from the bearing centre along x of "rig" [m]
float64 y_m                 # journal centre displacement from the bearing centre along y of "rig" [m]
