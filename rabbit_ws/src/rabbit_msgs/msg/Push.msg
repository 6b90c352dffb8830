# A push on the hip, as a person gripping the torso would give it (seed: walking is
# started with a push; pushed back, the robot walks backward).
std_msgs/Header header
geometry_msgs/Vector3 force # world frame [N]; x forward, z up (y ignored: planar)
float64 duration            # [s], from the first sample after reception
