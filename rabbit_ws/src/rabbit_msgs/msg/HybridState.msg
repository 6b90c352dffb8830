# The estimated hybrid state of RABBIT for one sample (the estimator's output).
# Coordinates as in the URDF: q = (base_x [m], base_z [m], base_pitch [rad],
# left_hip, left_knee, right_hip, right_knee [rad]); v their rates [m/s, rad/s].

std_msgs/Header header
uint64 cycle                # the RawSensors.cycle this estimate comes from

uint8 LEG_NONE = 255
uint8 LEG_LEFT = 0
uint8 LEG_RIGHT = 1
uint8 stance_leg            # the leg taken as pinned for this estimate (LEG_*)

float64[7] q
float64[7] v
float64 theta               # virtual-support-leg angle, stance foot -> hip, from vertical [rad]
float64 theta_dot           # [rad/s]
float64 sigma               # angular momentum about the stance foot [kg m^2/s] (seed eq. 15)
float64[2] com              # centre of mass (x, z) [m]
float64[2] com_velocity     # [m/s]
float64[2] hip              # hip (x, z) [m]
float64[2] hip_velocity     # [m/s]
float64[2] swing_foot       # swing foot (x, z) [m]
float64[2] swing_foot_velocity  # [m/s]
float64 boom_height_error   # hip height from the boom pitch encoder minus the kinematic one [m]
bool valid                  # false: inputs stale or inconsistent; do not act on it
