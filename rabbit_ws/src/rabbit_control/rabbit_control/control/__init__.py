"""The HZD controller: virtual-constraint tracking (joint PD or input-output linearisation),
standing posture, torque saturation and the safe command.

Exports are resolved lazily (``from rabbit_control.control import HzdController``) so that
the other cores can import :mod:`rabbit_control.control.validation` without a cycle.
"""
from importlib import import_module

_EXPORTS = {
    "HzdController": "hzd_controller", "ControllerConfig": "hzd_controller", "ControllerOutput": "hzd_controller",
    "MODE_SAFE": "hzd_controller", "MODE_STAND": "hzd_controller", "MODE_WALK": "hzd_controller",
    "MODE_PASSIVE": "hzd_controller", "PinnedOutputDynamics": "output_dynamics",
    "FrictionFeedForward": "friction", "double_support_gravity_torque": "standing",
    "hand_built_gait": "demo_gait", "GaitEvaluator": "hzd_controller", "PowerBasisCurves": "fast_bezier",
    "constraint_surface_state": "hzd_controller",
}
__all__ = list(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(import_module(f"rabbit_control.control.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module 'rabbit_control.control' has no attribute {name!r}")
