"""The HZD controller: virtual-constraint tracking (joint PD or input-output linearisation),
standing posture, torque saturation and the safe command."""
from rabbit_control.control.demo_gait import hand_built_gait
from rabbit_control.control.friction import FrictionFeedForward
from rabbit_control.control.hzd_controller import (MODE_PASSIVE, MODE_SAFE, MODE_STAND, MODE_WALK, ControllerConfig,
                                                   ControllerOutput, GaitEvaluator, HzdController,
                                                   constraint_surface_state)
from rabbit_control.control.output_dynamics import PinnedOutputDynamics
from rabbit_control.control.standing import double_support_gravity_torque
from rabbit_control.hzd.fast import PowerBasisCurves   # the fast gait evaluators live in hzd/fast.py

__all__ = ["HzdController", "ControllerConfig", "ControllerOutput", "MODE_SAFE", "MODE_STAND", "MODE_WALK",
           "MODE_PASSIVE", "PinnedOutputDynamics", "FrictionFeedForward", "double_support_gravity_torque",
           "hand_built_gait", "GaitEvaluator", "PowerBasisCurves", "constraint_surface_state"]
