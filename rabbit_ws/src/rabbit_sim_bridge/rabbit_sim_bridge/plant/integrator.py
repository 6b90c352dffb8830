"""Fixed-step RK4 for q_dot = v, v_dot = a(q, v), and event location inside a step.

The configuration space of RABBIT's model is R^7 (two prismatic and five revolute,
non-continuous joints), so ``pin.integrate`` is plain addition and is written as such.
"""
from __future__ import annotations

from typing import Callable, TypeVar

import numpy as np

T = TypeVar("T")

# a(q, v) -> qdd (7,): the acceleration of one RK4 stage.
AccelFn = Callable[[np.ndarray, np.ndarray], np.ndarray]


def rk4_step(q: np.ndarray, v: np.ndarray, a0: np.ndarray, h: float,
             accel: AccelFn) -> tuple[np.ndarray, np.ndarray]:
    """One classical Runge-Kutta step of size ``h`` [s] from (q, v) whose acceleration ``a0`` is known."""
    half = 0.5 * h
    v2 = v + half * a0
    a2 = accel(q + half * v, v2)
    v3 = v + half * a2
    a3 = accel(q + half * v2, v3)
    v4 = v + h * a3
    a4 = accel(q + h * v3, v4)
    sixth = h / 6.0
    # q1 = q + h/6 (v + 2 v2 + 2 v3 + v4), v1 = v + h/6 (a0 + 2 a2 + 2 a3 + a4), accumulated in place.
    q1 = v2 + v3
    q1 *= 2.0
    q1 += v
    q1 += v4
    q1 *= sixth
    q1 += q
    v1 = a2 + a3
    v1 *= 2.0
    v1 += a0
    v1 += a4
    v1 *= sixth
    v1 += v
    return q1, v1


def locate_crossing(g: Callable[[float], tuple[float, T]], g0: float, t1: float, g1: float, at_t1: T,
                    at_t0: T, *, tolerance_s: float, max_iterations: int = 80) -> tuple[float, T]:
    """The last time in [0, t1] before ``g`` turns negative, found by the Illinois method.

    ``g(t)`` returns (value, payload); ``g0 = g(0) >= 0 > g1 = g(t1)``. Returns (t, payload)
    with g(t) >= 0 and the true crossing within ``tolerance_s`` after t.
    """
    a, fa, pa = 0.0, g0, at_t0
    b, fb = t1, g1
    side = 0
    for _ in range(max_iterations):
        if b - a <= tolerance_s:
            break
        c = (a * fb - b * fa) / (fb - fa) if fb != fa else 0.5 * (a + b)
        if not a < c < b:
            c = 0.5 * (a + b)
        fc, pc = g(c)
        if fc < 0.0:
            b, fb = c, fc
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa, pa = c, fc, pc
            if side == +1:
                fb *= 0.5
            side = +1
        if fc == 0.0:
            break
    return a, pa
