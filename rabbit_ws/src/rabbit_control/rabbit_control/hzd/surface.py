"""The constraint surface Z: RABBIT's configuration as a function of theta when y = 0.

On Z the four actuated angles follow the virtual constraints, h0(q) = hd(theta)
(seed eq. 14, 19), and theta = pitch + hip_st + beta(knee_st) fixes the torso pitch
(``outputs.VirtualLegGeometry``). With the stance foot pinned at (foot_x, 0) the hip
sits at foot + r(knee_st) (sin theta, cos theta). So every one of the seven
coordinates is a function q(theta), and on Z

    v = q'(theta) theta_dot,       a = q'(theta) theta_ddot + q''(theta) theta_dot^2,

with ' = d/d theta. This module evaluates q, q', q'' on arrays of theta.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rabbit_description.model import IPITCH, IX, IZ, NQ
from rabbit_control.hzd.bezier import bezier_all
from rabbit_control.hzd.outputs import VirtualLegGeometry, h0_indices


@dataclass(frozen=True)
class SurfacePoints:
    """q(theta) and its theta-derivatives at N values of theta, for stance leg ``stance``."""

    theta: np.ndarray     # (N,) [rad]
    s: np.ndarray         # (N,) normalised phase (theta - theta_plus)/(theta_minus - theta_plus)
    hd: np.ndarray        # (4, N) [rad] stance hip, stance knee, swing hip, swing knee
    dhd: np.ndarray       # (4, N) d hd / d theta [rad/rad]
    ddhd: np.ndarray      # (4, N) d2 hd / d theta2 [rad/rad^2]
    q: np.ndarray         # (N, 7) [m, rad]
    dq: np.ndarray        # (N, 7) dq/dtheta [m/rad, rad/rad]
    ddq: np.ndarray       # (N, 7) d2q/dtheta2
    stance: int
    foot_x_m: float

    @property
    def n(self) -> int:
        return self.theta.shape[0]


def surface_points(geometry: VirtualLegGeometry, alpha: np.ndarray, theta_plus: float, theta_minus: float,
                   theta: np.ndarray, *, stance: int = 0, foot_x_m: float = 0.0) -> SurfacePoints:
    """q(theta), q'(theta), q''(theta) on Z for the Bézier coefficients ``alpha`` (4, M+1) [rad]."""
    th = np.atleast_1d(np.asarray(theta, dtype=float))
    span = theta_minus - theta_plus
    s = (th - theta_plus) / span
    b, db, ddb = bezier_all(alpha, s)
    hd, dhd, ddhd = b, db / span, ddb / (span * span)
    hip, knee = hd[0], hd[1]
    dhip, dknee = dhd[0], dhd[1]
    ddhip, ddknee = ddhd[0], ddhd[1]

    beta, beta_k, beta_kk = geometry.knee_offset_derivatives(knee)
    pitch = th - hip - beta
    dpitch = 1.0 - dhip - beta_k * dknee
    ddpitch = -ddhip - beta_kk * dknee**2 - beta_k * ddknee

    r, r_k, r_kk = geometry.leg_length_derivatives(knee)
    dr = r_k * dknee
    ddr = r_kk * dknee**2 + r_k * ddknee
    sin, cos = np.sin(th), np.cos(th)
    x = foot_x_m + r * sin
    dx = dr * sin + r * cos
    ddx = ddr * sin + 2 * dr * cos - r * sin
    z = r * cos
    dz = dr * cos - r * sin
    ddz = ddr * cos - 2 * dr * sin - r * cos

    n = th.shape[0]
    q, dq, ddq = np.zeros((n, NQ)), np.zeros((n, NQ)), np.zeros((n, NQ))
    for arr, (vx, vz, vp, vh) in ((q, (x, z, pitch, hd)), (dq, (dx, dz, dpitch, dhd)), (ddq, (ddx, ddz, ddpitch, ddhd))):
        arr[:, IX], arr[:, IZ], arr[:, IPITCH] = vx, vz, vp
        arr[:, list(h0_indices(stance))] = vh.T
    return SurfacePoints(theta=th, s=s, hd=hd, dhd=dhd, ddhd=ddhd, q=q, dq=dq, ddq=ddq,
                         stance=stance, foot_x_m=foot_x_m)
