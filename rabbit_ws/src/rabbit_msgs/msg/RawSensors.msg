# What RABBIT's dSPACE board reads in one 1.5 ms sample: raw integer counts and
# switch states, exactly as the hardware gives them. No velocities: the hardware
# measures none. Published by the simulator bridge (or a hardware driver) on
# /rabbit/hw/sensors.
#
# Joint order everywhere: left_hip, left_knee, right_hip, right_knee (the URDF's
# actuated-joint order). Angle conventions: rabbit_description/urdf.py.

std_msgs/Header header      # stamp: time of the sample (sim time in lockstep); frame_id unused
uint64 cycle                # sample index k; sample k is taken at k * 1.5 ms

# Absolute joint encoders on the gear output (seed Table 1: 8192 counts/rev).
# angle (rad) = counts * 2 pi / 8192, zero = straight joint (plus calibration offset).
int32[4] joint_counts

# Incremental motor-shaft encoders (seed Table 1: 250 counts/rev before the 50:1
# gear, so 12500 counts per joint revolution), counted from power-on.
int32[4] motor_counts

# Torso angle w.r.t. the vertical of the stabilising bar (counts; counts/rev in the
# parameter file, sensors.torso_encoder_counts_per_rev); + = leaning forward.
int32 torso_counts

# Boom (stabilising bar) encoders on the central tower (counts of the bar angle;
# sensors.boom_encoder_counts_per_rev). Surge: the bar's yaw, distance travelled =
# angle * boom_radius_m. Pitch: the bar's elevation, hip height =
# boom_pivot_height_m + boom_radius_m * sin(angle).
int32 boom_surge_counts
int32 boom_pitch_counts

# Contact switches at the leg ends, (left, right); true = closed (leg end touching).
bool[2] contact
