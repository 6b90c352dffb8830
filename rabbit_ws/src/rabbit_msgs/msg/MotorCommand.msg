# The four joint torques for one 1.5 ms period, answering one sensor sample.
# Published by the HZD controller on /rabbit/hw/command; the bridge applies it
# (zero-order hold) for the period that follows sample `cycle`.

std_msgs/Header header      # stamp: time of the sensor sample it answers
uint64 cycle                # the RawSensors.cycle this command answers
float64[4] effort           # joint torques [N m], order left_hip, left_knee, right_hip, right_knee;
                            # + accelerates the joint angle in its + direction (+y rotation)

# Which law produced the effort.
uint8 MODE_SAFE = 0         # the documented safe command (damping only; see README "Safety")
uint8 MODE_STAND = 1        # posture hold before walking
uint8 MODE_WALK = 2         # HZD virtual-constraint tracking
uint8 MODE_PASSIVE = 3      # zero torque (tests, simulation studies)
uint8 mode
