"""Initial states of the plant: standing in double support, or pinned on one foot.

Both return (q (7,), v (7,), in_contact (left, right)) in the conventions of
docs/CONVENTIONS.md, computed with the plant's own model.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from rabbit_description.model import IPITCH, IX, IZ, NV, RabbitModel
from rabbit_sim_bridge.plant.errors import InitialStateError

State = tuple[np.ndarray, np.ndarray, tuple[bool, bool]]


def standing_state(rabbit: RabbitModel, *, stance_width_m: float = 0.3, knee_rad: float = 0.3,
                   pitch_rad: float = 0.0, height_m: float = 0.0) -> State:
    """At rest in a symmetric open stance, feet ``stance_width_m`` apart, hip above their midpoint.

    With ``height_m`` > 0 the robot is held that high above the ground (feet free), as
    before a drop.
    """
    try:
        q = rabbit.standing_configuration(stance_width_m=stance_width_m, knee_rad=knee_rad, pitch_rad=pitch_rad)
    except ValueError as exc:
        raise InitialStateError(f"standing state: {exc}") from None
    data = rabbit.create_data()
    feet = rabbit.foot_positions(data, q)
    q[IX] -= 0.5 * (feet[0, 0] + feet[1, 0])
    q[IZ] += height_m - 0.5 * (feet[0, 1] + feet[1, 1])
    grounded = height_m == 0.0
    return q, np.zeros(NV), (grounded, grounded)


def pinned_state(rabbit: RabbitModel, stance_leg: int, angles_rad: Sequence[float],
                 rates_radps: Sequence[float], *, foot_x_m: float = 0.0) -> State:
    """Single support on ``stance_leg`` (0 left, 1 right) with its foot at (foot_x_m, 0).

    ``angles_rad`` and ``rates_radps`` are the five angular coordinates and rates (base_pitch,
    left_hip, left_knee, right_hip, right_knee), the seed's five-DOF model (eq. 4); the hip
    position and velocity follow from the pinned foot (seed eq. 2).
    """
    if stance_leg not in (0, 1):
        raise InitialStateError(f"pinned state: stance_leg must be 0 (left) or 1 (right), got {stance_leg!r}")
    angles = np.asarray(angles_rad, dtype=float).reshape(-1)
    rates = np.asarray(rates_radps, dtype=float).reshape(-1)
    if angles.shape != (5,) or rates.shape != (5,) or not (np.all(np.isfinite(angles)) and np.all(np.isfinite(rates))):
        raise InitialStateError("pinned state: angles_rad and rates_radps must each be 5 finite numbers "
                                "(base_pitch, left_hip, left_knee, right_hip, right_knee)")
    data = rabbit.create_data()
    q = np.zeros(NV)
    q[IPITCH:] = angles
    foot = rabbit.foot_position(data, q, stance_leg)  # hip at the origin
    q[IX], q[IZ] = foot_x_m - foot[0], -foot[1]
    v = np.zeros(NV)
    v[IPITCH:] = rates
    J = rabbit.foot_jacobian(data, q, stance_leg)
    # The base columns of the foot Jacobian are the identity: v_base = -J_angles @ rates.
    v[IX:IZ + 1] = -J[:, IPITCH:] @ rates
    in_contact = (stance_leg == 0, stance_leg == 1)
    free = 1 - stance_leg
    z_free = rabbit.foot_position(data, q, free)[1]
    if z_free < 0.0:
        raise InitialStateError(f"pinned state: the swing foot is below the ground (z = {z_free:.4f} m)")
    return q, v, in_contact
