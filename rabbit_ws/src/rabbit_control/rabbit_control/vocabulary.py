"""The graph's vocabulary, shared by the cores and the messages, written once (rclpy-free).

The cores never import message classes; these constants equal the rabbit_msgs ones
(a test checks them: rabbit_control/test/test_vocabulary.py).
"""
from enum import IntEnum

# Legs (rabbit_msgs/HybridState.LEG_*)
LEG_LEFT = 0
LEG_RIGHT = 1
LEG_NONE = 255


class Phase(IntEnum):
    """The leg-commutation state (rabbit_msgs/GaitPhase.PHASE_*)."""

    STANDING = 0
    SINGLE_LEFT = 1
    SINGLE_RIGHT = 2
    FALLEN = 3
    STOPPED = 4


# Controller modes (rabbit_msgs/MotorCommand.MODE_*, HzdStatus.mode)
MODE_SAFE = 0      # the documented safe command (joint damping)
MODE_STAND = 1     # posture hold before walking
MODE_WALK = 2      # HZD virtual-constraint tracking
MODE_PASSIVE = 3   # zero torque
