# One occurrence of a condition found by the monitor (rotor_rig.diagnostics.Event), published twice: at its
# onset (active true, clear_s NaN) and when it clears (active false, clear_s set). An instantaneous finding
# (e.g. a dropped block) goes out once, already cleared (clear_s = onset_s).
#
# header.stamp is onset_s for the onset message and clear_s for the clear message, in the rig's clock
# (simulation time, the data's clock).
std_msgs/Header header

# "rub", "subharmonic", "oil_whirl", "resonance", "alert", "danger", "chaos", "unbalance_change", "preload",
# "crack" or "sensor_fault" (rotor_rig.diagnostics.CONDITIONS). A rub's fractional lines locked to the
# keyphasor (1/2X, 1/3X) are "subharmonic"; a forward line at 0.38-0.49X that keeps its order as the speed
# changes is "oil_whirl".
string condition

# Where: a plane ("disk2"), a channel ("disk2_x"), "keyphasor", "speed", "blocks", or "machine" for the
# conditions judged over every plane at once (unbalance_change, preload, crack).
string probe

float64 onset_s           # when the condition began [s] (the start of the first revolution that showed it)
float64 clear_s           # when it ended [s]; NaN while active
float64 order             # order of the line involved (subharmonic, oil whirl; resonance 1.0) [-]; NaN if none
int64 revolution          # revolution index at the onset; -1 if none
float64 value             # the key figure: rub score [-], line amplitude [m], critical speed [rpm],
                          # peak-to-peak [m], unbalance change: the 1X step [m], preload: the journal
                          # centerline shift [m], crack: the 2X change or peak [m], ...; NaN if none
string detail             # a short human-readable reason
bool active               # true from onset to clear
