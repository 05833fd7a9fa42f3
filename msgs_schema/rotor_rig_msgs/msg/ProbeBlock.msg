# One block of probe samples, all channels, on the rig's absolute sample grid (t_k = k / sample_rate_hz).
#
# header.stamp is the time of the first sample of the block (sample index first_sample_index), in the rig's
# clock (simulation time when use_sim_time is set). header.frame_id is "rig": the inertial frame of MODEL.md
# section 2 (x horizontal, y vertically up, z along the shaft from node 1), in which the angles below lie.
std_msgs/Header header

# Sampling rate of every channel [Hz] (25600 by default).
float64 sample_rate_hz

# One entry per channel, in the order the channels appear in data.
string[] channel_names          # e.g. "disk2_x"
float64[] mounting_angles_deg   # probe direction in the x-y plane [deg], from +x towards +y (the spin sense)
int32[] nodes                   # FE node the probe looks at (1-based, as in the configuration: 1..15)

# Unit of every value in data: "m" (displacement) or "V" (probe output voltage, gap volts).
string units

# Samples per channel in this block (n); data holds len(channel_names) * n values.
uint32 samples_per_channel

# Channel-major samples: data[c * samples_per_channel + k] is sample k of channel c, in units.
float64[] data

# Absolute index of the first sample (0 at the start of the run). Block i+1 is contiguous with block i
# exactly when its first_sample_index equals first_sample_index + samples_per_channel of block i.
uint64 first_sample_index
