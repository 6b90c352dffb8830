"""The outputs' second derivative on the pinned model: y'' = Lf^2 h + LgLf h u (seed Appendix).

Single support, stance foot ``st`` pinned (seed eq. 3), on the 7-DOF model with the
reflected rotor inertia:

    [ D_e  -E^T ] [ qdd ]   [ B u - (C_e qd + G_e) ]        E = d(foot_st)/dq  (2 x 7)
    [ E     0   ] [ F   ] = [ -Edot qd             ]

so qdd = a0 + A u. With y = h0(q) - hd(theta(q)) (seed eq. 14),

    y'   = H qd,                 H = H0 - hd'(theta) J_theta            (4 x 7)
    y''  = H qdd - hd'' theta_dot^2 - hd' (Jdot_theta qd)
         = [H a0 - hd'' theta_dot^2 - hd' Jdot_theta qd]  +  [H A] u
         =          Lf^2 h                               +  LgLf h u.

The decoupling matrix LgLf h = H A depends on q only (seed Appendix). The base rates
in ``v`` are replaced by the ones that keep the stance foot still, so any consistent
measurement of the angles and their rates defines the pinned state.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from rabbit_control.hzd.outputs import VirtualLegGeometry, h0_jacobian
from rabbit_description.model import B as B_ACTUATED, NV, RabbitModel

_XZ = slice(0, 3, 2)   # (x, z) rows of a 6 x n frame Jacobian


class PinnedOutputDynamics:
    """LgLf h and Lf^2 h of the virtual-constraint outputs with the stance foot pinned."""

    def __init__(self, rabbit: RabbitModel) -> None:
        self.rabbit = rabbit
        self.data = rabbit.create_data()
        self.geometry = VirtualLegGeometry(rabbit.params.femur.length_m, rabbit.params.tibia.length_m)
        self._H0 = (h0_jacobian(0), h0_jacobian(1))
        self._K = np.zeros((NV + 2, NV + 2))
        self._rhs = np.zeros((NV + 2, 5))
        self._rhs[:NV, :4] = B_ACTUATED
        self._v = np.zeros(NV)
        # Pinocchio 3 fills the upper triangle of D_e only, Pinocchio 4 both: check once
        M = pin.crba(rabbit.model, self.data, pin.neutral(rabbit.model) + 0.3)
        self._symmetrize = not np.array_equal(M, M.T)

    def pinned_velocity(self, q: np.ndarray, v: np.ndarray, st: int) -> tuple[np.ndarray, np.ndarray]:
        """(v with the base rates that keep foot ``st`` still, that foot's (2, 7) Jacobian)."""
        model, data = self.rabbit.model, self.data
        pin.computeJointJacobians(model, data, q)
        J = pin.getFrameJacobian(model, data, self.rabbit.foot_frame[st], pin.LOCAL_WORLD_ALIGNED)[_XZ, :]
        vp = self._v
        vp[:] = v
        vp[:2] = -J[:, 2:] @ vp[2:]
        return vp, J

    def terms(self, q: np.ndarray, v: np.ndarray, st: int, dhd: np.ndarray,
              ddhd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(LgLf h (4x4, u in URDF actuated order), Lf^2 h (4,), H (4x7), v pinned (7,)).

        ``dhd``, ``ddhd``: d hd/d theta and d^2 hd/d theta^2 at theta(q) (stance order).
        """
        rabbit, model, data = self.rabbit, self.rabbit.model, self.data
        vp, J = self.pinned_velocity(q, v, st)
        K, rhs = self._K, self._rhs
        K[:NV, :NV] = pin.crba(model, data, q)            # D_e, with the rotor inertia as armature
        if self._symmetrize:
            K[:NV, :NV] = np.triu(K[:NV, :NV]) + np.triu(K[:NV, :NV], 1).T
        rhs[:NV, 4] = -pin.nonLinearEffects(model, data, q, vp)     # -(C_e qd + G_e)
        rhs[NV:, 4] = -rabbit.foot_acceleration_bias(data, q, vp, st)
        K[:NV, NV:] = -J.T
        K[NV:, :NV] = J
        X = solve(K, rhs)
        geo = self.geometry
        Jth = geo.theta_jacobian(q, st)
        theta_dot = float(Jth @ vp)
        H = self._H0[st] - np.outer(dhd, Jth)
        drift = -ddhd * theta_dot * theta_dot - dhd * geo.theta_dot_jacobian_times_v(q, vp, st)
        return H @ X[:NV, :4], H @ X[:NV, 4] + drift, H, vp.copy()


def solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A x = b by LAPACK dgesv (np.linalg.solve's checks cost more than the solve at this size).

    Raises:
        numpy.linalg.LinAlgError: A is singular.
    """
    _, _, x, info = lapack.dgesv(A, b)
    if info != 0:
        raise np.linalg.LinAlgError(f"singular matrix (dgesv info {info})")
    return x
