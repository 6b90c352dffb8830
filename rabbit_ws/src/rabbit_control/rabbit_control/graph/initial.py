"""Initial states for a walk, from a gait: at rest in its post-impact posture, or on its orbit."""
from __future__ import annotations

from typing import Optional

import numpy as np

from rabbit_control.hzd.analysis import analyze_gait, geometry_of
from rabbit_control.hzd.gait import Gait
from rabbit_control.hzd.surface import surface_points
from rabbit_description.model import RabbitModel

STARTS = ("rest", "orbit")


def initial_state(gait: Gait, start: str, rabbit: Optional[RabbitModel] = None, *, stance: int = 0
                  ) -> tuple[np.ndarray, np.ndarray, tuple[bool, bool]]:
    """(q, v, feet on the ground) to start a walk from.

    ``rest``: the gait's configuration at theta_plus -- the open stance just after an
    impact, both feet on the ground (impact invariance puts the rear foot there) -- at
    rest: the seed's "servoed to a nominal open stance", waiting for the push.
    ``orbit``: the same configuration with the fixed point's post-impact velocity,
    v = q'(theta_plus) theta_dot_plus, in single support on ``stance`` (the front leg).
    """
    if start not in STARTS:
        raise ValueError(f"start must be one of {STARTS}, got {start!r}")
    rabbit = rabbit if rabbit is not None else RabbitModel()
    pts = surface_points(geometry_of(rabbit), gait.alpha, gait.theta_plus, gait.theta_minus,
                         np.array([gait.theta_plus]), stance=stance)
    q = pts.q[0].copy()
    if start == "rest":
        return q, np.zeros(7), (True, True)
    an = analyze_gait(gait, rabbit)
    theta_dot_plus = float(an.theta_dot[0])
    contact = (stance == 0, stance == 1)
    return q, pts.dq[0] * theta_dot_plus, contact
