"""Joint-friction feed-forward: the model of IJRR 2004 Table 1, regularised at zero speed.

    tau_f(qdot) = F_v qdot + F_s tanh(qdot / w_reg)        [N m], per actuated joint

(F_v viscous [N m s/rad], F_s Coulomb [N m] from the parameter file). The plant's
friction opposes the motion, so the controller *adds* tau_f to its command. tanh
replaces sgn so that the command is continuous through zero speed, where the measured
velocity is dominated by encoder quantisation (w_reg is a few times that noise).
"""
from __future__ import annotations

import numpy as np

from rabbit_description.parameters import RabbitParameters


class FrictionFeedForward:
    """tau_f(qdot) for the four actuated joints (URDF order), scaled by ``scale``."""

    def __init__(self, params: RabbitParameters, *, scale: float, regularisation_rad_s: float) -> None:
        self.viscous_nms = scale * np.asarray(params.viscous_friction_nms, dtype=float)
        self.coulomb_nm = scale * np.asarray(params.coulomb_friction_nm, dtype=float)
        self.regularisation_rad_s = float(regularisation_rad_s)

    def torque(self, qdot_actuated: np.ndarray) -> np.ndarray:
        """Friction torque to add to the command [N m] at joint rates ``qdot_actuated`` [rad/s]."""
        return self.viscous_nms * qdot_actuated + self.coulomb_nm * np.tanh(qdot_actuated / self.regularisation_rad_s)
