"""The impact at the end of a step on Z, delta_zero, and impact invariance of Z.

At theta_minus the swing foot strikes the ground (seed eq. 5,
``rabbit_description.dynamics.impact_map``); the legs are then relabelled (only the
stance index flips). On Z the pre-impact velocity is v- = q'(theta_minus) theta_dot-,
and the impact is linear in v-, so everything here is "per unit theta_dot-".

delta_zero (seed eq. 16): sigma+ = delta_zero sigma-, sigma- the angular momentum about
the stance foot before impact, sigma+ the angular momentum about the new stance foot
(the impacting foot) after it. The impulse acts at the impacting foot, so the angular
momentum about that point is conserved through the impact.

Impact invariance (Westervelt, Grizzle, Koditschek, IEEE TAC 2003): a state on Z at
theta_minus lands on Z after impact and relabelling iff
    hd(theta_plus) = R hd(theta_minus)          (alpha_0 = R alpha_M, R swaps stance/swing)
    theta_plus = theta of the new stance leg at q-
    d hd/d theta (theta_plus) = R-relabelled joint rates of v+ / theta_dot+
The last fixes alpha_1 = alpha_0 + (theta_minus - theta_plus)/M * (H0_new v+)/theta_dot+,
which depends only on alpha_M and alpha_{M-1} (through v-), so it can be imposed after
the other coefficients are chosen. Requiring the swing foot on the ground at
theta_minus is made exact by building alpha_M and theta_plus from the end
configuration (``end_of_step``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rabbit_description.dynamics import impact_map
from rabbit_description.model import RabbitModel
from rabbit_control.errors import GaitError
from rabbit_control.hzd.outputs import VirtualLegGeometry, h0, h0_jacobian
from rabbit_control.hzd.surface import surface_points

RELABEL = (2, 3, 0, 1)  # row permutation R: (st hip, st knee, sw hip, sw knee) after the legs swap


@dataclass(frozen=True)
class ImpactOnSurface:
    """The impact from the end of a step on Z (stance foot at the origin), per unit theta_dot- [rad/s]."""

    q_minus: np.ndarray              # (7,) configuration at theta_minus [m, rad]
    v_minus: np.ndarray              # (7,) pre-impact velocity per unit theta_dot-
    v_plus: np.ndarray               # (7,) post-impact velocity per unit theta_dot-
    impulse: np.ndarray              # (2,) (I_T, I_N) on the impacting foot [N s per rad/s]
    sigma_minus_rate: float          # sigma- per unit theta_dot- = I(theta_minus) [kg m^2]
    sigma_plus_rate: float           # sigma+ per unit theta_dot- [kg m^2]
    theta_dot_plus_rate: float       # theta_dot+ per unit theta_dot- [1]
    theta_plus_of_q: float           # theta of the new stance leg at q- [rad]
    swing_foot_minus: np.ndarray     # (2,) impacting foot (x, z) at q- [m]
    swing_velocity_minus: np.ndarray  # (2,) impacting foot (x, z) velocity before impact [m/s per rad/s]
    lift_velocity_plus: np.ndarray   # (2,) former stance foot velocity after impact [m/s per rad/s]
    joint_rates_plus: np.ndarray     # (4,) relabelled h0 rates after impact, per unit theta_dot-

    @property
    def delta_zero(self) -> float:
        """sigma+ / sigma- (seed eq. 16)."""
        return self.sigma_plus_rate / self.sigma_minus_rate


def impact_on_surface(rabbit: RabbitModel, data, geometry: VirtualLegGeometry, alpha: np.ndarray,
                      theta_plus: float, theta_minus: float, *, stance: int = 0) -> ImpactOnSurface:
    """Apply the rigid impact (seed eq. 5) to the end-of-step state on Z."""
    sw = 1 - stance
    end = surface_points(geometry, alpha, theta_plus, theta_minus, np.array([theta_minus]), stance=stance)
    q, v = end.q[0], end.dq[0]
    v_plus, impulse = impact_map(rabbit, data, q, v, [sw])
    foot_sw = rabbit.foot_position(data, q, sw)
    sigma_minus = rabbit.angular_momentum_about(data, q, v, np.zeros(2))
    sigma_plus = rabbit.angular_momentum_about(data, q, v_plus, foot_sw)
    theta_dot_plus = float(geometry.theta_jacobian(q, sw) @ v_plus)
    return ImpactOnSurface(
        q_minus=q, v_minus=v, v_plus=v_plus, impulse=impulse[0],
        sigma_minus_rate=sigma_minus, sigma_plus_rate=sigma_plus, theta_dot_plus_rate=theta_dot_plus,
        theta_plus_of_q=geometry.theta(q, sw), swing_foot_minus=foot_sw,
        swing_velocity_minus=rabbit.foot_velocity(data, q, v, sw),
        lift_velocity_plus=rabbit.foot_velocity(data, q, v_plus, stance),
        joint_rates_plus=h0_jacobian(sw) @ v_plus)


def invariance_residuals(impact: ImpactOnSurface, alpha: np.ndarray, theta_plus: float, theta_minus: float,
                         *, stance: int = 0) -> tuple[np.ndarray, np.ndarray, float]:
    """(position residual (4,) [rad], velocity residual (4,) [rad/rad], theta_plus residual [rad]).

    position: h0(q-, relabelled) - hd(theta_plus); velocity: relabelled rates of v+
    / theta_dot+ - d hd/d theta (theta_plus); all zero when Z is impact invariant.
    """
    M = alpha.shape[1] - 1
    span = theta_minus - theta_plus
    pos = h0(impact.q_minus, 1 - stance) - alpha[:, 0]
    vel = impact.joint_rates_plus / impact.theta_dot_plus_rate - M * (alpha[:, 1] - alpha[:, 0]) / span
    return pos, vel, impact.theta_plus_of_q - theta_plus


def impose_impact_invariance(rabbit: RabbitModel, data, geometry: VirtualLegGeometry, alpha: np.ndarray,
                             theta_plus: float, theta_minus: float) -> tuple[np.ndarray, ImpactOnSurface]:
    """alpha with alpha_0 and alpha_1 set from alpha_M, alpha_{M-1} so Z is impact invariant.

    A walking gait also needs theta_dot+/theta_dot- > 0 (the impact does not reverse the
    step); the design imposes it as a constraint, the analysis reports it.
    """
    a = np.array(alpha, dtype=float)
    M = a.shape[1] - 1
    if M < 3:
        raise GaitError(f"impact invariance needs Bézier degree M >= 3, got {M}")
    imp = impact_on_surface(rabbit, data, geometry, a, theta_plus, theta_minus)
    if not abs(imp.theta_dot_plus_rate) > 1e-9:
        raise GaitError(f"the impact at theta_minus={theta_minus:.4f} rad stops theta "
                        f"(theta_dot+/theta_dot- = {imp.theta_dot_plus_rate:.3g}); Z cannot be made invariant")
    a[:, 0] = a[list(RELABEL), M]
    a[:, 1] = a[:, 0] + (theta_minus - theta_plus) / M * imp.joint_rates_plus / imp.theta_dot_plus_rate
    return a, imp


def end_of_step(geometry: VirtualLegGeometry, theta_minus: float, pitch_rad: float, stance_knee_rad: float,
                swing_knee_rad: float) -> tuple[np.ndarray, float, float]:
    """(alpha_M (4,) [rad], theta_plus [rad], reach [m]) from the configuration at impact.

    Both feet on the ground: r(k_st) cos(theta_minus) = r(k_sw) cos(theta_plus), the
    swing foot ahead of the hip (theta_plus < 0). ``reach`` = r(k_sw) - r(k_st)
    cos(theta_minus) >= 0 is how far the swing leg could still extend; when it is
    negative the swing foot cannot reach the ground and theta_plus is clipped to 0.
    """
    (r_st, r_sw), _, _ = geometry.leg_length_derivatives(np.array([stance_knee_rad, swing_knee_rad]))
    height = r_st * math.cos(theta_minus)
    reach = float(r_sw - height)
    theta_plus = -math.acos(min(height / r_sw, 1.0))
    (b_st, b_sw), _, _ = geometry.knee_offset_derivatives(np.array([stance_knee_rad, swing_knee_rad]))
    alpha_m = np.array([theta_minus - pitch_rad - b_st, stance_knee_rad,
                        theta_plus - pitch_rad - b_sw, swing_knee_rad])
    return alpha_m, theta_plus, reach
