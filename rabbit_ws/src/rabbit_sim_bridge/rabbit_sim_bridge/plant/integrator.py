"""Fixed-step RK4 for q_dot = v, v_dot = a(q, v), and event location inside a step.

The configuration space of RABBIT's model is R^7 (two prismatic and five revolute,
non-continuous joints), so ``pin.integrate`` is plain addition and is written as such.
"""
from __future__ import annotations

from typing import Callable, Sequence, TypeVar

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


def rk4_step_values(q: Sequence[float], v: Sequence[float], a0: Sequence[float], h: float,
                    accel: Callable[[tuple, tuple], Sequence[float]]) -> tuple[tuple, tuple]:
    """:func:`rk4_step` for R^7 on floats (``accel`` takes and returns 7 floats): the same operations in
    the same order on each coordinate, so the same results, without numpy's per-call cost on 7-vectors
    (written out: a loop or a comprehension costs as much as the arithmetic)."""
    half = 0.5 * h
    q0, q1, q2, q3, q4, q5, q6 = q
    v0, v1, v2, v3, v4, v5, v6 = v
    a0_, a1_, a2_, a3_, a4_, a5_, a6_ = a0
    # stage 2: (q + h/2 v, v2 = v + h/2 a0)
    s0, s1, s2, s3, s4, s5, s6 = V2 = (v0 + half * a0_, v1 + half * a1_, v2 + half * a2_, v3 + half * a3_,
                                       v4 + half * a4_, v5 + half * a5_, v6 + half * a6_)
    b0, b1, b2, b3, b4, b5, b6 = accel((q0 + half * v0, q1 + half * v1, q2 + half * v2, q3 + half * v3,
                                             q4 + half * v4, q5 + half * v5, q6 + half * v6), V2)
    # stage 3: (q + h/2 v2, v3 = v + h/2 a2)
    t0, t1, t2, t3, t4, t5, t6 = V3 = (v0 + half * b0, v1 + half * b1, v2 + half * b2, v3 + half * b3,
                                       v4 + half * b4, v5 + half * b5, v6 + half * b6)
    c0, c1, c2, c3, c4, c5, c6 = accel((q0 + half * s0, q1 + half * s1, q2 + half * s2, q3 + half * s3,
                                        q4 + half * s4, q5 + half * s5, q6 + half * s6), V3)
    # stage 4: (q + h v3, v4 = v + h a3)
    u0, u1, u2, u3, u4, u5, u6 = V4 = (v0 + h * c0, v1 + h * c1, v2 + h * c2, v3 + h * c3,
                                       v4 + h * c4, v5 + h * c5, v6 + h * c6)
    d0, d1, d2, d3, d4, d5, d6 = accel((q0 + h * t0, q1 + h * t1, q2 + h * t2, q3 + h * t3,
                                        q4 + h * t4, q5 + h * t5, q6 + h * t6), V4)
    sixth = h / 6.0
    # rk4_step's in-place accumulation: ((((k2 + k3) * 2 + k1) + k4) * h/6) + x
    qn = (((s0 + t0) * 2.0 + v0 + u0) * sixth + q0, ((s1 + t1) * 2.0 + v1 + u1) * sixth + q1,
          ((s2 + t2) * 2.0 + v2 + u2) * sixth + q2, ((s3 + t3) * 2.0 + v3 + u3) * sixth + q3,
          ((s4 + t4) * 2.0 + v4 + u4) * sixth + q4, ((s5 + t5) * 2.0 + v5 + u5) * sixth + q5,
          ((s6 + t6) * 2.0 + v6 + u6) * sixth + q6)
    vn = (((b0 + c0) * 2.0 + a0_ + d0) * sixth + v0, ((b1 + c1) * 2.0 + a1_ + d1) * sixth + v1,
          ((b2 + c2) * 2.0 + a2_ + d2) * sixth + v2, ((b3 + c3) * 2.0 + a3_ + d3) * sixth + v3,
          ((b4 + c4) * 2.0 + a4_ + d4) * sixth + v4, ((b5 + c5) * 2.0 + a5_ + d5) * sixth + v5,
          ((b6 + c6) * 2.0 + a6_ + d6) * sixth + v6)
    return qn, vn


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
