"""Touchdown of a foot: the rigid impact (seed eq. 5) and the contact set right after it.

The seed's impact is plastic and without slip at the striking foot, and assumes the
former stance foot leaves the ground "without interaction". The plant does not assume
either; it solves the impact's complementarity problem with Coulomb friction at
velocity level (:func:`.complementarity.solve_and_choose`): with the Delassus operator
A = E D^-1 E^T the feet's velocities after an impulse P are u+ = u- + A P, and every
foot that strikes or was on the ground either

* sticks:  u+ = 0, P_N >= 0, |P_T| <= mu P_N (the seed's impact at the striking foot),
* slides:  u+_z = 0, P_T = -mu s P_N, P_N >= 0, s u+_x >= 0 (the impulse on the cone's
  edge, the foot moving against it), or
* leaves:  P = 0, u+_z >= 0.

Every such solution dissipates (the kinetic energy changes by u+ . P - 1/2 P^T A P <= 0).
Among them the rule of :func:`.complementarity.choose` picks, with the seed's impact as
the reference: the striking feet sticking and the others leaving if that is consistent,
otherwise the fewest feet changed from it, then the most contact. Without friction the
problem has exactly one solution (A positive definite); with it, rigid-body theory does
not always single one out, hence the documented rule.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from rabbit_description.linalg import solve
from rabbit_description.model import RabbitModel
from rabbit_sim_bridge.plant import complementarity as lcp
from rabbit_sim_bridge.plant.contact import ContactMode, FootMode
from rabbit_sim_bridge.plant.errors import PlantError


@dataclass(frozen=True)
class ImpactOutcome:
    """Post-impact velocity and contact set of a touchdown."""

    v_plus: np.ndarray                 # (7,) [m/s, rad/s]
    mode: ContactMode                  # contact mode just after the impact
    impulse: np.ndarray                # (2, 2) rows (I_T, I_N) [N s] per foot
    lifted: tuple[int, ...]            # grounded feet that left the ground
    slipping: tuple[int, ...]          # feet that leave the impact sliding (impulse on the cone's edge)
    dissipated_j: float = 0.0          # kinetic energy the impact removed [J] (>= 0)


def resolve_impact(rabbit: RabbitModel, data, q: np.ndarray, v_minus: np.ndarray, striking: Sequence[int],
                   before: ContactMode, mu: float, tol: lcp.Tolerances | None = None, *,
                   mass_matrix: np.ndarray | None = None, feet_jacobian: np.ndarray | None = None) -> ImpactOutcome:
    """Post-impact state when the feet ``striking`` touch the ground at configuration ``q``.

    ``mass_matrix`` (D_e, 7x7) and ``feet_jacobian`` (E, 4x7: rows (x, z) of the left then the right
    foot) at ``q``, when the caller has them (the plant's dynamics at the touchdown state); otherwise
    they are computed with ``data``.

    Raises:
        PlantError: no contact set satisfies the impact's complementarity conditions (the
            message lists what each set violates).
    """
    tol = tol if tol is not None else lcp.Tolerances()
    striking = tuple(sorted(striking))
    candidates = tuple(sorted(set(striking) | set(before.grounded)))
    M = mass_matrix if mass_matrix is not None else rabbit.mass_matrix(data, q)
    E = (feet_jacobian if feet_jacobian is not None
         else np.vstack([rabbit.foot_jacobian(data, q, leg) for leg in (0, 1)]))
    Minv_Et = solve(M, E.T)
    A = E @ Minv_Et
    u_minus = E @ v_minus
    current, reference = _impact_modes(candidates, striking)
    pick, tried = lcp.solve_and_choose(A, u_minus, candidates, (0, 0), current, reference, mu, tol,
                                       velocity_level=True)
    if pick is None:
        raise PlantError(f"touchdown of feet {striking} (grounded before: {before.grounded}): no contact set "
                         "satisfies the impact's complementarity conditions; "
                         + "; ".join(f"{c.mode.describe()}: {', '.join(c.violations)}" for c in tried))
    v_plus = v_minus + Minv_Et @ pick.forces.reshape(4)
    lifted = tuple(j for j in before.grounded if pick.mode.feet[j] is FootMode.FREE)
    slipping = tuple(j for j in candidates if pick.mode.feet[j] is FootMode.SLIDE)
    return ImpactOutcome(v_plus, pick.mode, pick.forces.copy(), lifted, slipping, lcp.dissipation_j(pick, A))


_MODES: dict = {}   # (candidates, striking) -> (current, reference): four keys at most


def _impact_modes(candidates: tuple, striking: tuple) -> tuple[ContactMode, ContactMode]:
    """The feet ``candidates`` all sticking (the set the problem starts from) and the seed's impact: the
    feet ``striking`` sticking, the others leaving (the rule's reference). Built once per key (frozen)."""
    got = _MODES.get((candidates, striking))
    if got is None:
        current = ContactMode()
        for leg in candidates:
            current = current.with_foot(leg, FootMode.STICK)
        reference = ContactMode()
        for leg in striking:
            reference = reference.with_foot(leg, FootMode.STICK)
        got = _MODES[(candidates, striking)] = (current, reference)
    return got
