"""Gravity compensation in double support (both feet on the ground, standing).

Statically, with both feet pinned, B u + E^T F = G(q) (seed eq. 1 at rest; E the
stacked (4 x 7) foot Jacobians, F the two feet's (F_T, F_N)). Seven equations, eight
unknowns: the base rows fix F up to one internal force (the feet pushing apart or
together), and among those solutions the one with the smallest joint torques is taken:

    F = F_p + lambda n     (F_p: least-norm solution of the base rows, n: their null vector)
    u = r - lambda d,      r = G_a - E_a^T F_p,  d = E_a^T n,  lambda = (r . d) / (d . d)
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from rabbit_description.model import ACTUATED, RabbitModel

_XZ = [0, 2]


def double_support_gravity_torque(rabbit: RabbitModel, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """The least-norm joint torques (4,) [N m] (URDF order) that hold ``q`` at rest on both feet."""
    model = rabbit.model
    G = pin.computeGeneralizedGravity(model, data, q)
    pin.computeJointJacobians(model, data, q)
    E = np.vstack([pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)[_XZ, :] for f in rabbit.foot_frame])
    Et = E.T
    U, S, Vt = np.linalg.svd(Et[:3], full_matrices=True)       # base rows: 3 x 4
    Fp = Vt[:3].T @ ((U.T @ G[:3]) / S)
    n = Vt[3]
    Ea = Et[list(ACTUATED)]
    r = G[list(ACTUATED)] - Ea @ Fp
    d = Ea @ n
    return r - (r @ d) / (d @ d) * d
