# Ground truth from the simulator: contact forces and hybrid events for one sample.
std_msgs/Header header
uint64 cycle
bool[2] in_contact          # (left, right) leg end on the ground (plant's contact mode)
float64[2] normal_force     # ground reaction normal force per leg [N]
float64[2] tangential_force # ground reaction tangential (x) force per leg [N]
float64 kinetic_energy      # [J]
float64 potential_energy    # [J]
float64[4] applied_effort   # torque actually applied after saturation and friction [N m]
string[] events             # hybrid events in the last period: "impact left", "liftoff right", "slip left",
                            # "fall: hip below 0.3 m", "saturated right_knee", ...
