"""Gravity compensation in double support (both feet on the ground, standing).

Statically, with both feet pinned, B u + E^T F = G(q) (seed eq. 1 at rest; E the
stacked (4 x 7) foot Jacobians, F the two feet's (F_T, F_N)). Seven equations, eight
unknowns: the three base rows fix F up to one internal force (the feet pushing apart
or together), and among those solutions the one with the smallest joint torques is
taken:

    min_F |G_a - E_a^T F|^2   subject to   E_b^T F = G_b,      u = G_a - E_a^T F

(a = actuated rows, b = base rows), solved through its 7 x 7 KKT system.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from rabbit_control.control.output_dynamics import solve
from rabbit_description.model import ACTUATED, RabbitModel

_XZ = slice(0, 3, 2)
_ACT = slice(ACTUATED[0], ACTUATED[-1] + 1)
_BASE = slice(0, ACTUATED[0])


def double_support_gravity_torque(rabbit: RabbitModel, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """The least-norm joint torques (4,) [N m] (URDF order) that hold ``q`` at rest on both feet."""
    model = rabbit.model
    G = pin.computeGeneralizedGravity(model, data, q)
    pin.computeJointJacobians(model, data, q)
    Et = np.empty((7, 4))
    for i, f in enumerate(rabbit.foot_frame):
        Et[:, 2 * i:2 * i + 2] = pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)[_XZ, :].T
    Ea, Eb = Et[_ACT], Et[_BASE]
    K = np.zeros((7, 7))
    K[:4, :4] = Ea.T.dot(Ea)          # .dot: the BLAS calls of @, cheaper
    K[:4, 4:] = Eb.T
    K[4:, :4] = Eb
    rhs = np.concatenate((Ea.T.dot(G[_ACT]), G[_BASE]))
    F = solve(K, rhs)[:4]
    return G[_ACT] - Ea.dot(F)
