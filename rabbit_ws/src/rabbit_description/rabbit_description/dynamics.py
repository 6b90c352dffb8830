"""RABBIT's contact dynamics and impact map, as pure functions of a RabbitModel.

Shared physics: the simulator's plant (with its own, possibly perturbed, model) and
the gait designer (with the nominal model) both call these. Notation of the seed,
"Mathematical Model":

    D_e(q) qdd + C_e(q, qd) qd + G_e(q) = B u + E(q)^T F            (seed eq. 1/3)

with E the (x, z) Jacobian of the feet in contact and F their ground reaction forces
(F = (F_T, F_N) per foot, world x and z). A pinned foot adds E qdd + Edot qd = 0.

Impact (seed eq. 5): rigid, instantaneous, no rebound, no slip at the impacting foot;
the former stance foot leaves the ground without interaction:

    D_e (qd+ - qd-) = E_2^T I_F,     E_2 qd+ = 0.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from rabbit_description.model import NV, RabbitModel


def contact_jacobian(rabbit: RabbitModel, data, q: np.ndarray, legs: Sequence[int]) -> np.ndarray:
    """Stacked (2 len(legs), 7) foot Jacobians, rows (x, z) per leg."""
    if not legs:
        return np.zeros((0, NV))
    return np.vstack([rabbit.foot_jacobian(data, q, leg) for leg in legs])


def constrained_dynamics(rabbit: RabbitModel, data, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                         legs: Sequence[int], *, baumgarte: tuple[float, float] = (0.0, 0.0),
                         foot_ref: np.ndarray | None = None,
                         external: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Accelerations and reaction forces with the feet ``legs`` pinned (seed eq. 3).

    Args:
        tau: generalized forces (7,) already including B u, friction and pushes.
        legs: feet in contact (0 left, 1 right); empty = flight.
        baumgarte: (k_p [1/s^2], k_d [1/s]) constraint stabilisation; with ``foot_ref``
            ((len(legs), 2) contact points) the position drift is also corrected.
        external: optional extra generalized force (7,).
    Returns:
        (qdd (7,), F (len(legs), 2) with rows (F_T, F_N) [N]).
    """
    M = rabbit.mass_matrix(data, q)
    h = rabbit.nonlinear_effects(data, q, v)
    rhs = tau - h if external is None else tau - h + external
    if not legs:
        return np.linalg.solve(M, rhs), np.zeros((0, 2))
    J = contact_jacobian(rabbit, data, q, legs)
    gamma = np.concatenate([rabbit.foot_acceleration_bias(data, q, v, leg) for leg in legs])
    kp, kd = baumgarte
    if kd:
        gamma = gamma + kd * (J @ v)
    if kp and foot_ref is not None:
        pos = np.concatenate([rabbit.foot_position(data, q, leg) for leg in legs])
        gamma = gamma + kp * (pos - np.asarray(foot_ref, dtype=float).ravel())
    n = J.shape[0]
    K = np.zeros((NV + n, NV + n))
    K[:NV, :NV] = M
    K[:NV, NV:] = -J.T
    K[NV:, :NV] = J
    sol = np.linalg.solve(K, np.concatenate([rhs, -gamma]))
    return sol[:NV], sol[NV:].reshape(len(legs), 2)


def impact_map(rabbit: RabbitModel, data, q: np.ndarray, v_minus: np.ndarray,
               legs: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """Post-impact velocity and impulse for the feet ``legs`` striking the ground (seed eq. 5).

    Solves [D -E^T; E 0] [qd+; I_F] = [D qd-; 0]. Feet not in ``legs`` are free (the
    former stance leg lifts off without interaction, as the seed assumes).
    Returns (qd+ (7,), impulse (len(legs), 2) rows (I_T, I_N) [N s]).
    """
    M = rabbit.mass_matrix(data, q)
    J = contact_jacobian(rabbit, data, q, legs)
    n = J.shape[0]
    K = np.zeros((NV + n, NV + n))
    K[:NV, :NV] = M
    K[:NV, NV:] = -J.T
    K[NV:, :NV] = J
    sol = np.linalg.solve(K, np.concatenate([M @ v_minus, np.zeros(n)]))
    return sol[:NV], sol[NV:].reshape(len(legs), 2)
