"""The plant's settings: ground model, integration, actuators, fall thresholds.

Every field has a unit in its name; ``None`` means "take it from the robot's parameter
file" (torque limit, friction coefficient). Validation happens at construction and
names the field.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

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

    ground: str = "rigid"                   # "rigid" (seed eqs. 3, 5) or "compliant" (Hunt-Crossley)
    rigid_substeps: int = 1                 # RK4 steps per control period on rigid ground
    compliant_substeps: int = 10            # RK4 steps per period on compliant ground (0.15 ms: stiff contact)
    joint_friction: bool = True             # viscous + Coulomb gear friction (IJRR Table 1)
    friction_smoothing_radps: float = 0.05  # Coulomb sgn(qd) regularised as qd / sqrt(qd^2 + eps^2)
    torque_limit_nm: float | None = None    # None: actuators.torque_limit_nm of the parameter file
    friction_coefficient: float | None = None  # ground mu; None: ground.friction_coefficient
    # Compliant ground: F_N = k d^n (1 + 3/2 alpha d_dot), F_T = -mu F_N vx / sqrt(vx^2 + v_eps^2).
    compliant_stiffness_n_per_m_n: float = 5.0e6   # k [N / m^n]: 1 mm under half RABBIT's weight
    compliant_exponent: float = 1.5                # n (Hertz contact)
    # alpha (Hunt & Crossley 1975): restitution e ~ 1 - 2/3 alpha v, so landings at 0.5 m/s are near-plastic
    compliant_damping_s_per_m: float = 3.0
    compliant_slip_velocity_mps: float = 0.01      # v_eps of the regularised Coulomb law
    compliant_slip_report_mps: float = 0.03        # a foot on the ground faster than this is "slipping"
    # Falls (events): the robot is down when any of these points is lower than its threshold.
    fall_hip_height_m: float = 0.35
    fall_torso_tip_height_m: float = 0.5
    fall_knee_height_m: float = 0.02
    freeze_on_fall: bool = True              # after a fall the state is held (robot lying still)
    # Rigid contact bookkeeping.
    drift_tolerance_m: float = 1e-10         # contact-point drift (m, and m/s) beyond which it is projected out
    event_time_tolerance_s: float = 1e-10    # precision of located events (touchdown, lift-off, slip)
    max_transitions_per_period: int = 32     # more contact changes than this in one period = chatter (error)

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
