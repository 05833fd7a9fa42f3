# Rub-impact state of one rub node (the disk against the stator ring).
int32 node                  # FE node of the rub (1-based)
bool in_contact             # penetration > 0
float64 normal_force_n      # normal contact force, >= 0 [N]
float64 penetration_m       # radial penetration into the stator, 0 when not in contact [m]
float64 friction_torque_nm  # Coulomb friction torque on the shaft [N m] (opposes the rotation)
