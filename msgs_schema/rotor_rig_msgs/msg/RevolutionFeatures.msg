# What the condition monitor measured over one revolution (rotor_rig.diagnostics.Features), from the probe
# blocks, keyphasor pulses and speed alone (never the ground truth).
#
# header.stamp is the end of the revolution (t_end_s, the keyphasor pulse that closes it), in the rig's clock
# (simulation time). header.frame_id is "rig" (see ProbeBlock.msg), the frame of the centerline below.
std_msgs/Header header

int64 revolution          # revolution index: 0 opens at the first keyphasor pulse the monitor saw
float64 t_start_s         # keyphasor instant that opens it [s]
float64 t_end_s           # keyphasor instant that closes it [s]
float64 speed_rpm         # mean speed over it, 60 / (t_end_s - t_start_s) [rpm]

# Per analysed probe channel (channels of a plane with bad data are left out), index i in every array.
string[] probe_names      # channel name, e.g. "disk2_x"
float64[] amp_1x_m        # 1X amplitude, 0-peak [m]
float64[] phase_1x_deg    # 1X phase lag from the keyphasor (Bently convention), in [0, 360) [deg]
float64[] amp_2x_m        # 2X amplitude, 0-peak [m]
float64[] phase_2x_deg    # 2X phase lag, in [0, 360) [deg]
float64[] pp_m            # overall peak-to-peak of the samples over the revolution [m]
float64[] dc_m            # mean reading over the revolution [m]

# Per analysed X/Y plane, index j in every array.
string[] plane_names      # e.g. "disk2"
float64[] centerline_x_m  # mean shaft position along x of "rig" [m]
float64[] centerline_y_m  # mean shaft position along y of "rig" [m]
float64[] max_radius_m    # largest |(x, y)| over the revolution, from the probes' origin [m]
float64[] rub_score       # rub indicator's combined score (>= 1: rub evidence) [-]

# Non-harmonic lines of each plane's latest full-spectrum window, index l in every array.
string[] line_plane       # the plane the line belongs to (one of plane_names)
float64[] line_order      # |frequency| / rotation frequency [-]
float64[] line_amplitude_m  # radius of the whirl component [m]
string[] line_direction   # "forward" (with the rotation) or "reverse"
