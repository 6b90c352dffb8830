"""Fast, per-cycle evaluators of a gait's virtual constraints, beside the reference forms they
must equal (:mod:`.bezier`, :mod:`.surface`; ``test/hzd/test_fast.py`` checks them to 1e-12).

* :class:`PowerBasisCurves`: hd(s) and its s-derivatives in the power basis.
  :mod:`.bezier` evaluates the Bernstein form directly (tens of microseconds a call in
  Python). Each gait is converted once to power-basis coefficients,

      b(s) = sum_k alpha_k C(M,k) s^k (1-s)^(M-k) = sum_j a_j s^j,
      a_j  = sum_{k<=j} alpha_k C(M,k) C(M-k, j-k) (-1)^(j-k),

  and per cycle needs one vector of powers of s and three small matrix-vector products
  (the derivatives' coefficients are precomputed too).
* :class:`GaitEvaluator`: a gait's hd(theta), hd'(theta), hd''(theta) and s, with the torso
  lean offset and the hold rule outside s in [0, 1] (what the controller applies).
* :func:`constraint_surface_state`: the state (q, v) on the constraint surface Z at one
  (theta, theta_dot): the scalar, per-cycle form of :func:`.surface.surface_points`
  (vectorised, ~10x slower for one point).

The controller (``rabbit_control.control.hzd_controller``) uses these; its commands are a
function of their exact floating-point results, so any change here must keep them bit for
bit (the numpy products below are the ones whose rounding the controller was built on).
"""
from __future__ import annotations

import math
from math import comb
from typing import TYPE_CHECKING

import numpy as np

from rabbit_control.hzd.outputs import VirtualLegGeometry, h0_indices
from rabbit_description.model import IPITCH, IX, IZ, NQ

if TYPE_CHECKING:  # pragma: no cover
    from rabbit_control.hzd.gait import Gait


class PowerBasisCurves:
    """(b, db/ds, d2b/ds2) of Bézier curves with coefficients ``alpha`` (n, M+1) at one s."""

    def __init__(self, alpha: np.ndarray) -> None:
        alpha = np.atleast_2d(np.asarray(alpha, dtype=float))
        M = alpha.shape[1] - 1
        if M < 2:
            raise ValueError(f"need degree >= 2, got {M}")
        T = np.zeros((M + 1, M + 1))          # a = alpha @ T
        for k in range(M + 1):
            for j in range(k, M + 1):
                T[k, j] = comb(M, k) * comb(M - k, j - k) * (-1) ** (j - k)
        a = alpha @ T
        j = np.arange(M + 1)
        self.degree = M
        self._a0 = a
        self._a1 = a[:, 1:] * j[1:]                      # coefficients of b' on s^0..s^(M-1)
        self._a2 = a[:, 2:] * (j[2:] * (j[2:] - 1))      # of b'' on s^0..s^(M-2)
        self._j = j
        self._jf = j.astype(float)    # the exponents as floats: s ** jf is s ** j (the same power loop, no cast)

    def evaluate(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        M = self.degree
        pw = s ** self._j
        return self._a0.dot(pw), self._a1.dot(pw[:M]), self._a2.dot(pw[:M - 1])   # .dot: the BLAS call of @

    def value(self, s: float) -> np.ndarray:
        """b(s) alone (the same product as ``evaluate(s)[0]``)."""
        return self._a0.dot(s ** self._j)


class GaitEvaluator:
    """A gait's virtual constraints evaluated fast (power basis, once per gait)."""

    def __init__(self, gait: "Gait") -> None:
        self.gait = gait
        self.name = gait.name
        self.theta_plus = float(gait.theta_plus)
        self.span = float(gait.theta_minus - gait.theta_plus)
        self._span2 = self.span * self.span
        self._curves = PowerBasisCurves(gait.alpha)
        self._zeros = np.zeros(4)
        self._posture: list | None = None

    def posture(self) -> list:
        """hd at theta_plus (s = 0) without lean offset, as floats: the open stance after an impact
        (``desired(theta_plus)[0]``, evaluated once)."""
        if self._posture is None:
            self._posture = self.desired(self.theta_plus)[0].tolist()
        return list(self._posture)

    def s_of_theta(self, theta: float) -> float:
        return (theta - self.theta_plus) / self.span

    def desired(self, theta: float, torso_offset_rad: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """(hd, d hd/d theta, d^2 hd/d theta^2, s) at theta, stance order, with the lean offset
        subtracted from both hip targets; outside s in [0, 1] hd is held (derivatives zero)."""
        s = (theta - self.theta_plus) / self.span
        if 0.0 <= s <= 1.0:
            b, db, ddb = self._curves.evaluate(s)
            dhd, ddhd = db / self.span, ddb / (self.span * self.span)
        else:
            b = self._curves.evaluate(min(max(s, 0.0), 1.0))[0]
            dhd = ddhd = self._zeros
        b[0] -= torso_offset_rad
        b[2] -= torso_offset_rad
        return b, dhd, ddhd, s

    def desired_values(self, theta: float, torso_offset_rad: float = 0.0) -> tuple[list, list, list, float]:
        """:meth:`desired` as lists of floats (the same operations, so the same values): what a
        per-cycle loop on Python scalars wants."""
        span = self.span
        s = (theta - self.theta_plus) / span
        c = self._curves
        if 0.0 <= s <= 1.0:
            M = c.degree
            pw = s ** c._jf
            b = c._a0.dot(pw).tolist()
            dhd = [x / span for x in c._a1.dot(pw[:M]).tolist()]
            span2 = self._span2
            ddhd = [x / span2 for x in c._a2.dot(pw[:M - 1]).tolist()]
        else:
            b = c.value(min(max(s, 0.0), 1.0)).tolist()
            dhd = [0.0, 0.0, 0.0, 0.0]
            ddhd = [0.0, 0.0, 0.0, 0.0]
        b[0] -= torso_offset_rad
        b[2] -= torso_offset_rad
        return b, dhd, ddhd, s


def constraint_surface_state(geometry: VirtualLegGeometry, gait: "Gait | GaitEvaluator", st: int, theta: float,
                             theta_dot: float, *, torso_offset_rad: float = 0.0, anchor_xz: tuple = (0.0, 0.0)
                             ) -> tuple[np.ndarray, np.ndarray]:
    """The state (q, v) on the constraint surface Z (y = 0, y' = 0) with this theta [rad] and
    theta_dot [rad/s], stance foot ``st`` pinned at ``anchor_xz`` [m].

    The scalar, per-cycle form of :func:`rabbit_control.hzd.surface.surface_points` (which
    is vectorised and ~10x slower for one point); a test checks that the two agree."""
    ev = gait if isinstance(gait, GaitEvaluator) else GaitEvaluator(gait)
    hd, dhd, _, _ = ev.desired_values(theta, torso_offset_rad)
    return surface_state(geometry, hd, dhd, st, theta, theta_dot, anchor_xz)


def surface_state(geometry: VirtualLegGeometry, hd, dhd, st: int, theta: float, theta_dot: float,
                  anchor_xz: tuple = (0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """:func:`constraint_surface_state` from hd(theta), hd'(theta) (stance order, 4 values each)
    already evaluated."""
    hip, knee, hip_sw, knee_sw = h0_indices(st)
    h0, h1, h2, h3 = (hd.tolist() if isinstance(hd, np.ndarray) else hd)
    d0, d1, d2, d3 = (dhd.tolist() if isinstance(dhd, np.ndarray) else dhd)
    lf, lt = geometry.lf, geometry.lt
    # theta = pitch + hip_st + beta(knee_st): VirtualLegGeometry.theta at pitch 0, then the pitch that gives theta
    b0 = 0.0 + h0
    b1 = b0 + h1
    pitch = theta - math.atan2(lf * math.sin(b0) + lt * math.sin(b1), lf * math.cos(b0) + lt * math.cos(b1))
    w_hip, w_knee = d0 * theta_dot, d1 * theta_dot
    # v_pitch = theta_dot - J_theta[hip, knee] . (v_hip, v_knee), J_theta from VirtualLegGeometry.theta_jacobian;
    # the same two-element dot product as before (its rounding is the one the controller was built on)
    r2 = lf * lf + lt * lt + 2 * lf * lt * math.cos(h1)
    w_pitch = theta_dot - float(np.dot((1.0, (lt * lt + lf * lt * math.cos(h1)) / r2), (w_hip, w_knee)))
    # hip - stance foot = (lf sin a1 + lt sin a2, lf cos a1 + lt cos a2), a1 femur, a2 tibia (world)
    a1 = pitch + h0
    a2 = a1 + h1
    w1 = w_pitch + w_hip
    w2 = w1 + w_knee
    q = [0.0] * NQ
    v = [0.0] * NQ
    q[IX] = anchor_xz[0] + lf * math.sin(a1) + lt * math.sin(a2)
    q[IZ] = anchor_xz[1] + lf * math.cos(a1) + lt * math.cos(a2)
    q[IPITCH] = pitch
    q[hip], q[knee], q[hip_sw], q[knee_sw] = h0, h1, h2, h3
    v[IX] = lf * math.cos(a1) * w1 + lt * math.cos(a2) * w2
    v[IZ] = -lf * math.sin(a1) * w1 - lt * math.sin(a2) * w2
    v[IPITCH] = w_pitch
    v[hip], v[knee], v[hip_sw], v[knee_sw] = w_hip, w_knee, d2 * theta_dot, d3 * theta_dot
    return np.array(q), np.array(v)

