"""The plant's settings: ground model, integration, actuators, fall thresholds.

Every field is declared with rabbit_runtime's ``setting()`` (unit, range, meaning), so
the bridge declares them as its parameters; unset (``None``) means "take it from the
robot's parameter file" (torque limit, friction coefficient). Validation happens at
construction and names the field.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

from rabbit_runtime.settings import setting
from rabbit_sim_bridge.plant.errors import ConfigError

GROUND_MODELS = ("rigid", "compliant")
_COUNTS = ("rigid_substeps", "compliant_substeps", "max_transitions_per_period")
_SWITCHES = ("joint_friction", "freeze_on_fall")
_MAY_BE_ZERO = ("compliant_damping_s_per_m", "fall_hip_height_m", "fall_torso_tip_height_m", "fall_knee_height_m")


def _check_number(name: str, value: object, *, positive: bool) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"PlantConfig.{name}: must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise ConfigError(f"PlantConfig.{name}: must be positive, got {value!r}")
    if value < 0:
        raise ConfigError(f"PlantConfig.{name}: must not be negative, got {value!r}")


@dataclass(frozen=True)
class PlantConfig:
    """How the plant integrates RABBIT's hybrid dynamics."""

    ground: str = setting("rigid", "-", "ground model: rigid (seed eqs. 3, 5) or compliant (Hunt-Crossley)",
                          choices=GROUND_MODELS)
    rigid_substeps: int = setting(1, "1", "RK4 steps per control period on rigid ground", lo=1, hi=1000, integer=True)
    compliant_substeps: int = setting(10, "1", "RK4 steps per period on compliant ground (0.15 ms: stiff contact)",
                                      lo=1, hi=10000, integer=True)
    joint_friction: bool = setting(True, "bool", "viscous + Coulomb gear friction in the plant (IJRR Table 1)")
    friction_smoothing_radps: float = setting(0.05, "rad/s", "Coulomb sgn(qd) regularised as qd / sqrt(qd^2 + eps^2)",
                                              lo=1e-9, hi=10.0)
    torque_limit_nm: float | None = setting(None, "N m", "actuator saturation; unset = actuators.torque_limit_nm "
                                            "of the parameter file", lo=1e-9, hi=1e4, optional=True, kind="float")
    friction_coefficient: float | None = setting(None, "1", "ground friction coefficient mu; unset = "
                                                 "ground.friction_coefficient of the parameter file", lo=1e-9, hi=10.0,
                                                 optional=True, kind="float")
    # Compliant ground: F_N = k d^n (1 + 3/2 alpha d_dot), F_T = -mu F_N vx / sqrt(vx^2 + v_eps^2).
    compliant_stiffness_n_per_m_n: float = setting(5.0e6, "N/m^n", "compliant ground stiffness k: 1 mm under half "
                                                   "RABBIT's weight", lo=1e-9, hi=1e12)
    compliant_exponent: float = setting(1.5, "1", "compliant ground exponent n (Hertz contact)", lo=1e-9, hi=10.0)
    # alpha (Hunt & Crossley 1975): restitution e ~ 1 - 2/3 alpha v, so landings at 0.5 m/s are near-plastic
    compliant_damping_s_per_m: float = setting(3.0, "s/m", "Hunt-Crossley damping alpha (e ~ 1 - 2/3 alpha v)",
                                               lo=0.0, hi=1e3)
    compliant_slip_velocity_mps: float = setting(0.01, "m/s", "v_eps of the regularised Coulomb law on compliant ground",
                                                 lo=1e-9, hi=10.0)
    compliant_slip_report_mps: float = setting(0.03, "m/s", "a foot on compliant ground faster than this is slipping",
                                               lo=1e-9, hi=10.0)
    # Falls (events): the robot is down when any of these points is lower than its threshold.
    fall_hip_height_m: float = setting(0.35, "m", "plant fall event: hip below this", lo=0.0, hi=2.0)
    fall_torso_tip_height_m: float = setting(0.5, "m", "plant fall event: torso tip below this", lo=0.0, hi=3.0)
    fall_knee_height_m: float = setting(0.02, "m", "plant fall event: a knee below this", lo=0.0, hi=1.0)
    freeze_on_fall: bool = setting(True, "bool", "after a fall the state is held (robot lying still)")
    # Rigid contact bookkeeping.
    drift_tolerance_m: float = setting(1e-10, "m", "contact-point drift (m, and m/s) beyond which it is projected out",
                                       lo=1e-15, hi=1e-2)
    event_time_tolerance_s: float = setting(1e-10, "s", "precision of located events (touchdown, lift-off, slip)",
                                            lo=1e-15, hi=1e-3)
    max_transitions_per_period: int = setting(32, "1", "more contact changes than this in one period = chatter (error)",
                                              lo=1, hi=10000, integer=True)

    def __post_init__(self) -> None:
        if self.ground not in GROUND_MODELS:
            raise ConfigError(f"PlantConfig.ground: {self.ground!r} is not one of {', '.join(GROUND_MODELS)}")
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _COUNTS:
                if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                    raise ConfigError(f"PlantConfig.{f.name}: must be a whole number >= 1, got {value!r}")
            elif f.name in _SWITCHES:
                if not isinstance(value, bool):
                    raise ConfigError(f"PlantConfig.{f.name}: must be true or false, got {value!r}")
            elif f.name != "ground" and value is not None:
                _check_number(f.name, value, positive=f.name not in _MAY_BE_ZERO)

    @property
    def substeps(self) -> int:
        """RK4 steps per control period for the selected ground model."""
        return self.rigid_substeps if self.ground == "rigid" else self.compliant_substeps
