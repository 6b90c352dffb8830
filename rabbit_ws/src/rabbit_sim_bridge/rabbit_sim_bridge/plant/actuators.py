"""RABBIT's actuators as the joints feel them: torque saturation and gear friction.

The reflected rotor inertia (J_r N^2 = 0.83 kg m^2, IJRR Table 1) is already the
joints' armature in the model's mass matrix, so it is not repeated here.
Joint order: left_hip, left_knee, right_hip, right_knee.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rabbit_description.parameters import RabbitParameters
from rabbit_description.urdf import ACTUATED_JOINTS


@dataclass(frozen=True)
class Saturation:
    """The effort that reaches the joints and which joints were limited."""

    effort_nm: tuple[float, float, float, float]
    saturated: tuple[bool, bool, bool, bool]

    @property
    def saturated_joints(self) -> tuple[str, ...]:
        return tuple(name for name, s in zip(ACTUATED_JOINTS, self.saturated) if s)


def saturate(effort_nm: np.ndarray, limit_nm: float) -> Saturation:
    """Clip each commanded torque to [-limit, +limit] [N m] and flag the clipped joints.

    Scalar arithmetic (four values, every cycle on the bridge's path): the same floats as
    ``np.clip`` (max then min; -0.0 stays -0.0), without its dispatch.
    """
    lo, hi = -limit_nm, limit_nm
    values = [float(e) for e in effort_nm]
    clipped = tuple(min(max(e, lo), hi) for e in values)
    flags = tuple(abs(e) > limit_nm for e in values)
    return Saturation(clipped, flags)  # type: ignore[arg-type]


class JointFriction:
    """Gear friction tau_f = F_v qd + F_s sgn(qd) [N m] opposing each joint's motion (IJRR Table 1).

    sgn is regularised as qd / sqrt(qd^2 + eps^2) so the torque is continuous through
    zero velocity (no stiction: below the breakaway torque a loaded joint creeps at a
    rate of order eps). Disabled, it returns zeros.
    """

    def __init__(self, params: RabbitParameters, *, enabled: bool, smoothing_radps: float) -> None:
        self.enabled = enabled
        self.viscous_nms = tuple(float(x) for x in params.viscous_friction_nms)
        self.coulomb_nm = tuple(float(x) for x in params.coulomb_friction_nm)
        self.smoothing_radps = float(smoothing_radps)
        self._eps2 = self.smoothing_radps ** 2

    def torque(self, joint_velocity_radps: np.ndarray) -> np.ndarray:
        """Friction torque (4,) [N m], positive along +qd (subtract it from the motor torque)."""
        if not self.enabled:
            return np.zeros(4)
        return np.array(self._torques(joint_velocity_radps.tolist()))

    def _torques(self, w: list[float]) -> list[float]:
        eps2 = self._eps2
        # Scalar arithmetic: four joints, evaluated at every RK4 stage.
        return [fv * x + fs * x / math.sqrt(x * x + eps2) for fv, fs, x in zip(self.viscous_nms, self.coulomb_nm, w)]

    def generalized_force(self, motor: tuple[float, ...], v: np.ndarray) -> np.ndarray:
        """Gamma (7,) = ``motor`` (B u plus any base force, 7 values) minus B tau_f(v [m/s, rad/s])."""
        if not self.enabled:
            return np.array(motor)
        # Unrolled scalar arithmetic: this runs at every RK4 stage.
        _, _, _, w0, w1, w2, w3 = v.tolist()
        (c0, c1, c2, c3), (s0, s1, s2, s3), e = self.viscous_nms, self.coulomb_nm, self._eps2
        return np.array((motor[0], motor[1], motor[2],
                         motor[3] - c0 * w0 - s0 * w0 / math.sqrt(w0 * w0 + e),
                         motor[4] - c1 * w1 - s1 * w1 / math.sqrt(w1 * w1 + e),
                         motor[5] - c2 * w2 - s2 * w2 / math.sqrt(w2 * w2 + e),
                         motor[6] - c3 * w3 - s3 * w3 / math.sqrt(w3 * w3 + e)))
