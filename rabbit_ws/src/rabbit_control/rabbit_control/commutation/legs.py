"""Which leg is which: the front leg, the first stance leg of a walk.

A step starts just after an impact with the stance foot ahead of the hip (theta_plus
< 0) and the swing foot behind it: the open stance the seed servoes RABBIT to before a
push starts the walk. So when walking begins from double support, the *front* leg (foot
ahead, smaller theta) is the stance leg and the rear leg lifts first. Every core that
needs a leg in double support (estimator reference, standing posture, walk start)
asks :func:`front_leg`, so they agree.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from rabbit_control.hzd.outputs import VirtualLegGeometry

from rabbit_control.vocabulary import LEG_LEFT, LEG_NONE, LEG_RIGHT  # noqa: F401 - re-exported


def front_leg(geometry: VirtualLegGeometry, q: np.ndarray, previous: Optional[int] = None,
              hysteresis_rad: float = 0.0) -> int:
    """The leg whose foot is further ahead of the hip (smaller theta) [0 left, 1 right].

    With ``previous`` the answer changes only when the other foot is ahead by more than
    ``hysteresis_rad`` of virtual-leg angle (feet side by side do not flicker); ties
    without a previous answer go to the left leg.
    """
    th = (geometry.theta(q, LEG_LEFT), geometry.theta(q, LEG_RIGHT))
    if previous not in (LEG_LEFT, LEG_RIGHT):
        return LEG_LEFT if th[0] <= th[1] else LEG_RIGHT
    other = 1 - previous
    return other if th[other] < th[previous] - hysteresis_rad else previous
