# What the HZD controller did this sample.
std_msgs/Header header
uint64 cycle
string gait                 # name of the active gait
float64 theta               # [rad]
float64 s                   # normalised phase (theta - theta_plus)/(theta_minus - theta_plus), 1
float64[4] y                # output h0(q) - hd(theta) [rad], order stance hip, stance knee, swing hip, swing knee
float64[4] dy               # [rad/s]
float64[4] h_desired        # hd(theta) [rad], same order
float64[4] h_actual         # h0(q) [rad], same order
float64 torso_offset        # lean offset added to the torso constraint [rad] (speed control)
bool saturated              # a torque hit the limit this sample
uint8 mode                  # MotorCommand.MODE_*
