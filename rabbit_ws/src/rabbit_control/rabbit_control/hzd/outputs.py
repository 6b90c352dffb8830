"""The virtual constraints of RABBIT: y = h0(q) - hd(theta(q), alpha) (seed eq. 10-12).

Coordinates for walking with stance leg ``st`` (0 left, 1 right), ``sw = 1 - st``:

    h0(q)    = (q_hip[st], q_knee[st], q_hip[sw], q_knee[sw])      [rad], the four
               actuated relative angles, stance pair first.
    theta(q) = atan2(x_hip - x_foot_st, z_hip - z_foot_st)          [rad], the
               virtual-support-leg angle; it depends on (pitch, hip_st, knee_st) only:
               theta = atan2(lf sin a1 + lt sin a2, lf cos a1 + lt cos a2),
               a1 = pitch + hip_st, a2 = a1 + knee_st (absolute femur/tibia angles).
    s        = (theta - theta_plus) / (theta_minus - theta_plus)   in [0, 1] over a step.

Relabelling at impact (the former swing leg becomes the stance leg) needs no change of
the seven coordinates: only ``st`` flips, so h0 swaps its pairs.

Speed by torso lean (seed: "increased forward lean provides increased walking
speed"): an offset d [rad] is subtracted from both hip targets; the legs' world
configuration at a given theta is unchanged and the torso leans forward by d.
"""
from __future__ import annotations

import math

import numpy as np

from rabbit_description.model import HIP, IPITCH, KNEE, NV

# rows of h0/hd: stance hip, stance knee, swing hip, swing knee
OUTPUT_NAMES = ("stance_hip", "stance_knee", "swing_hip", "swing_knee")


def h0_indices(stance: int) -> tuple[int, int, int, int]:
    sw = 1 - stance
    return (HIP[stance], KNEE[stance], HIP[sw], KNEE[sw])


def h0(q: np.ndarray, stance: int) -> np.ndarray:
    return np.asarray(q)[list(h0_indices(stance))]


def h0_jacobian(stance: int) -> np.ndarray:
    """(4, 7) constant Jacobian of h0."""
    H = np.zeros((4, NV))
    H[range(4), list(h0_indices(stance))] = 1.0
    return H


class VirtualLegGeometry:
    """theta(q) and its first two derivatives from the leg lengths alone (no Pinocchio)."""

    def __init__(self, femur_length_m: float, tibia_length_m: float) -> None:
        self.lf = float(femur_length_m)
        self.lt = float(tibia_length_m)

    def theta(self, q: np.ndarray, stance: int) -> float:
        a1 = q[IPITCH] + q[HIP[stance]]
        a2 = a1 + q[KNEE[stance]]
        return math.atan2(self.lf * math.sin(a1) + self.lt * math.sin(a2),
                          self.lf * math.cos(a1) + self.lt * math.cos(a2))

    def theta_jacobian(self, q: np.ndarray, stance: int) -> np.ndarray:
        """(7,) d theta / d q (theta = pitch + hip + beta(knee): constant in the first two)."""
        k = q[KNEE[stance]]
        lf, lt = self.lf, self.lt
        # theta = a1 + atan2(lt sin k, lf + lt cos k)  (the virtual leg sits behind the femur by beta(k))
        r2 = lf * lf + lt * lt + 2 * lf * lt * math.cos(k)
        dbeta_dk = (lt * lt + lf * lt * math.cos(k)) / r2
        J = np.zeros(NV)
        J[IPITCH] = 1.0
        J[HIP[stance]] = 1.0
        J[KNEE[stance]] = dbeta_dk
        return J

    def theta_dot_jacobian_times_v(self, q: np.ndarray, v: np.ndarray, stance: int) -> float:
        """d/dt(d theta/d q) . v  (the theta part of the output's drift term)."""
        lf, lt = self.lf, self.lt
        k = q[KNEE[stance]]
        kd = v[KNEE[stance]]
        r2 = lf * lf + lt * lt + 2 * lf * lt * math.cos(k)
        num = lt * lt + lf * lt * math.cos(k)
        # d/dk (num / r2)
        dnum = -lf * lt * math.sin(k)
        dr2 = -2 * lf * lt * math.sin(k)
        d2beta_dk2 = (dnum * r2 - num * dr2) / (r2 * r2)
        return d2beta_dk2 * kd * kd

    def virtual_leg_length(self, knee_rad: float) -> float:
        return math.sqrt(self.lf**2 + self.lt**2 + 2 * self.lf * self.lt * math.cos(knee_rad))

    # ---- vectorised forms (numpy arrays of knee angles), used on the constraint surface ----
    def leg_length_derivatives(self, knee_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(r [m], dr/dk [m/rad], d2r/dk2 [m/rad^2]) of the foot-to-hip distance r(k)."""
        k = np.asarray(knee_rad, dtype=float)
        lf, lt = self.lf, self.lt
        r = np.sqrt(lf * lf + lt * lt + 2 * lf * lt * np.cos(k))
        dr = -lf * lt * np.sin(k) / r
        ddr = (-lf * lt * np.cos(k) - dr * dr) / r  # from d/dk (r dr) = -lf lt cos k
        return r, dr, ddr

    def knee_offset_derivatives(self, knee_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(beta [rad], dbeta/dk, d2beta/dk2): the virtual leg lies beta(k) behind the femur,
        theta = pitch + hip + beta(knee), beta = atan2(lt sin k, lf + lt cos k)."""
        k = np.asarray(knee_rad, dtype=float)
        lf, lt = self.lf, self.lt
        beta = np.arctan2(lt * np.sin(k), lf + lt * np.cos(k))
        r2 = lf * lf + lt * lt + 2 * lf * lt * np.cos(k)
        num = lt * lt + lf * lt * np.cos(k)
        dbeta = num / r2
        ddbeta = (-lf * lt * np.sin(k) * r2 + num * 2 * lf * lt * np.sin(k)) / (r2 * r2)
        return beta, dbeta, ddbeta
