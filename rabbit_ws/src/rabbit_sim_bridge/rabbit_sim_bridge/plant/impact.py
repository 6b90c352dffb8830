"""Touchdown of a foot: the rigid impact (seed eq. 5) and the contact set right after it.

The seed's walking model assumes the former stance foot leaves the ground "without
interaction". The plant does not assume it; it picks the contact set the
complementarity conditions of a rigid impact allow: every foot kept on the ground
receives a normal impulse >= 0, every other candidate foot (striking or grounded
before) leaves with an upward vertical velocity (>= 0). Sets are tried in order: the
striking feet alone (the seed's case, the other foot lifts off), the striking and
grounded feet together (double support), then the rest. With D_e positive definite the
Delassus matrix E D_e^-1 E^T is too, so the conditions single out one set.
The impulses are then checked against the friction cone
|I_T| <= mu I_N. A single striking foot outside the cone -- or one no sticking set
suits, because stopping its horizontal motion would take a pulling normal impulse --
slides: the impact is recomputed with its impulse on the cone edge, the normal
velocity zeroed and the tangential one left free. In a double impact outside the cone the sticking impulses
are kept (a known simplification) and the foot leaves the impact sliding, from zero
tangential velocity, against the friction it lacked.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from rabbit_description.dynamics import impact_map
from rabbit_description.model import NV, RabbitModel
from rabbit_sim_bridge.plant.contact import ContactMode, FootMode
from rabbit_sim_bridge.plant.errors import PlantError


@dataclass(frozen=True)
class ImpactOutcome:
    """Post-impact velocity and contact set of a touchdown."""

    v_plus: np.ndarray                 # (7,) [m/s, rad/s]
    mode: ContactMode                  # contact mode just after the impact
    impulse: np.ndarray                # (2, 2) rows (I_T, I_N) [N s] per foot
    lifted: tuple[int, ...]            # grounded feet that left the ground
    slipping: tuple[int, ...]          # feet whose impulse fell outside the friction cone


def _vertical_velocity(rabbit: RabbitModel, data, q: np.ndarray, v: np.ndarray, leg: int) -> float:
    return float(rabbit.foot_jacobian(data, q, leg)[1] @ v)


def _sliding_impact(rabbit: RabbitModel, data, q: np.ndarray, v_minus: np.ndarray, leg: int,
                    direction: int, mu: float) -> tuple[np.ndarray, np.ndarray]:
    """Impact of foot ``leg`` with its impulse on the cone edge, I_T = -mu s I_N: solves
    [D -(E_z - mu s E_x)^T; E_z 0] [qd+; I_N] = [D qd-; 0]."""
    M = rabbit.mass_matrix(data, q)
    J = rabbit.foot_jacobian(data, q, leg)
    w = J[1] - mu * direction * J[0]
    K = np.zeros((NV + 1, NV + 1))
    K[:NV, :NV] = M
    K[:NV, NV] = -w
    K[NV, :NV] = J[1]
    sol = np.linalg.solve(K, np.concatenate((M @ v_minus, [0.0])))
    impulse = np.zeros((2, 2))
    impulse[leg] = (-mu * direction * sol[NV], sol[NV])
    return sol[:NV], impulse


def _contact_sets(striking: tuple[int, ...], candidates: tuple[int, ...]) -> list[tuple[int, ...]]:
    """Candidate post-impact contact sets, the seed's assumption (striking feet only) first."""
    subsets = [tuple(c for k, c in enumerate(candidates) if mask >> k & 1) for mask in range(1 << len(candidates))]
    ordered = [striking, candidates] + sorted(subsets, key=len, reverse=True)
    return list(dict.fromkeys(ordered))


def _sliding_outcome(rabbit: RabbitModel, data, q: np.ndarray, v_minus: np.ndarray, striking: tuple[int, ...],
                     before: ContactMode, candidates: tuple[int, ...], mu: float,
                     sticking_impulse_t: float | None) -> ImpactOutcome | None:
    """A single striking foot sliding through the impact with its impulse on the cone edge, the other
    grounded feet lifting off; None if that is inconsistent (or several feet strike)."""
    if len(striking) != 1:
        return None
    leg = striking[0]
    if sticking_impulse_t is not None:
        direction = -1 if sticking_impulse_t > 0 else 1   # the foot moves against the impulse it lacked
    else:
        direction = 1 if float(rabbit.foot_jacobian(data, q, leg)[0] @ v_minus) >= 0.0 else -1
    v_plus, impulse = _sliding_impact(rabbit, data, q, v_minus, leg, direction, mu)
    if impulse[leg, 1] < 0.0 or direction * float(rabbit.foot_jacobian(data, q, leg)[0] @ v_plus) < 0.0:
        return None
    others = tuple(j for j in candidates if j != leg)
    if any(_vertical_velocity(rabbit, data, q, v_plus, j) < 0.0 for j in others):
        return None
    mode = ContactMode().with_foot(leg, FootMode.SLIDE, direction)
    return ImpactOutcome(v_plus, mode, impulse, tuple(j for j in before.grounded if j != leg), (leg,))


def resolve_impact(rabbit: RabbitModel, data, q: np.ndarray, v_minus: np.ndarray, striking: Sequence[int],
                   before: ContactMode, mu: float) -> ImpactOutcome:
    """Post-impact state when the feet ``striking`` touch the ground at configuration ``q``."""
    striking = tuple(sorted(striking))
    candidates = tuple(sorted(set(striking) | set(before.grounded)))
    found = None
    for legs in _contact_sets(striking, candidates):
        v_plus, imp = impact_map(rabbit, data, q, v_minus, legs)  # seed eq. (5)
        tol = 1e-9 * (1.0 + float(np.max(np.abs(imp)))) if legs else 0.0
        if np.all(imp[:, 1] >= -tol) and all(_vertical_velocity(rabbit, data, q, v_plus, j) >= 0.0
                                             for j in candidates if j not in legs):
            found = legs, v_plus, imp
            break
    if found is None:
        # No sticking contact set is consistent (the striking foot would need a pulling normal
        # impulse to stop sliding): with friction the foot slides through the impact.
        slide = _sliding_outcome(rabbit, data, q, v_minus, striking, before, candidates, mu, None)
        if slide is None:
            raise PlantError(f"touchdown of feet {striking} (grounded before: {before.grounded}): no contact set "
                             "satisfies the impact's complementarity conditions, sticking or sliding")
        return slide
    legs, v_plus, imp = found
    lifted = tuple(j for j in before.grounded if j not in legs)
    impulse = np.zeros((2, 2))
    impulse[list(legs)] = imp
    mode = ContactMode()
    for j in legs:
        mode = mode.with_foot(j, FootMode.STICK)
    outside = tuple(j for j in legs if abs(impulse[j, 0]) > mu * impulse[j, 1])
    if outside and len(legs) == 1:
        slide = _sliding_outcome(rabbit, data, q, v_minus, striking, before, candidates, mu, impulse[legs[0], 0])
        if slide is not None:
            return slide
    for leg in outside:
        # Kept sticking impulses (a double impact); the foot leaves sliding against the friction it lacked.
        mode = mode.with_foot(leg, FootMode.SLIDE, -1 if impulse[leg, 0] > 0 else 1)
    return ImpactOutcome(v_plus, mode, impulse, lifted, outside)

