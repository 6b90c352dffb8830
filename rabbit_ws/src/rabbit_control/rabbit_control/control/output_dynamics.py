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

import math

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from rabbit_control.hzd.outputs import VirtualLegGeometry, h0_jacobian
from rabbit_description.model import B as B_ACTUATED, KNEE, NV, RabbitModel

_XZ = slice(0, 3, 2)   # (x, z) rows of a 6 x n frame Jacobian
_LWA = pin.LOCAL_WORLD_ALIGNED
_crba, _nle, _joint_jacobians = pin.crba, pin.nonLinearEffects, pin.computeJointJacobians
_frame_jacobian, _forward_kinematics = pin.getFrameJacobian, pin.forwardKinematics
_classical_acceleration = pin.getFrameClassicalAcceleration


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
        # buffers of the per-cycle evaluation (written in place, never handed out)
        self._frames = tuple(int(f) for f in rabbit.foot_frame)
        self._zeros = np.zeros(NV)
        self._jth = tuple(self.geometry.theta_jacobian(np.zeros(NV), st) for st in (0, 1))
        self._make_views()

    _VIEWS = ("_v_base", "_v_angles", "_D", "_KJt", "_KJ", "_rhs_nle")

    def _make_views(self) -> None:
        """Views of the buffers the per-cycle evaluation writes through."""
        self._v_base, self._v_angles = self._v[:2], self._v[2:]
        self._D, self._KJt, self._KJ = self._K[:NV, :NV], self._K[:NV, NV:], self._K[NV:, :NV]
        self._rhs_nle = self._rhs[:NV, 4]

    def __getstate__(self) -> dict:
        # a copy (copy.deepcopy, pickle) would turn the views into arrays of their own: rebuilt instead
        return {k: v for k, v in self.__dict__.items() if k not in self._VIEWS}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._make_views()

    def pinned_velocity(self, q: np.ndarray, v: np.ndarray, st: int) -> tuple[np.ndarray, np.ndarray]:
        """(v with the base rates that keep foot ``st`` still, that foot's (2, 7) Jacobian)."""
        model, data = self.rabbit.model, self.data
        _joint_jacobians(model, data, q)
        J = _frame_jacobian(model, data, self._frames[st], _LWA)[_XZ, :]
        vp = self._v
        vp[:] = v
        self._v_base[:] = (-J[:, 2:]).dot(self._v_angles)    # = -J[:, 2:] @ v[2:] (.dot: the same BLAS call)
        return vp, J

    def terms(self, q: np.ndarray, v: np.ndarray, st: int, dhd: np.ndarray,
              ddhd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(LgLf h (4x4, u in URDF actuated order), Lf^2 h (4,), H (4x7), v pinned (7,)).

        ``dhd``, ``ddhd``: d hd/d theta and d^2 hd/d theta^2 at theta(q) (stance order).
        """
        dhd, ddhd = np.asarray(dhd, dtype=float), np.asarray(ddhd, dtype=float)
        LgLf, Lf2, H, vp = self._terms(q, v, st, dhd, dhd.tolist(), ddhd.tolist())
        return LgLf, np.array(Lf2), H, vp.copy()

    def _terms(self, q: np.ndarray, v: np.ndarray, st: int, dhd: np.ndarray, dhd_values: list,
               ddhd_values: list) -> tuple[np.ndarray, list, np.ndarray, np.ndarray]:
        """:meth:`terms` with hd' given as an array and as floats, hd'' as floats; Lf^2 h as floats and
        the pinned v not copied. The same operations as the array form, in the same order."""
        model, data = self.rabbit.model, self.data
        vp, J = self.pinned_velocity(q, v, st)
        K, rhs = self._K, self._rhs
        self._D[...] = _crba(model, data, q)            # D_e, with the rotor inertia as armature
        if self._symmetrize:
            K[:NV, :NV] = np.triu(K[:NV, :NV]) + np.triu(K[:NV, :NV], 1).T
        np.negative(_nle(model, data, q, vp), out=self._rhs_nle)     # -(C_e qd + G_e)
        # -(J_dot v) of the stance foot: RabbitModel.foot_acceleration_bias, inlined
        _forward_kinematics(model, data, q, vp, self._zeros)
        a = _classical_acceleration(model, data, self._frames[st], _LWA).linear.tolist()
        rhs[NV, 4] = -a[0]
        rhs[NV + 1, 4] = -a[2]
        np.negative(J.T, out=self._KJt)
        self._KJ[...] = J
        X = solve(K, rhs)
        geo = self.geometry
        # Jth = geo.theta_jacobian(q, st) (the same expression), in a buffer
        Jth = self._jth[st]
        k = q[KNEE[st]]
        lf, lt = geo.lf, geo.lt
        Jth[KNEE[st]] = (lt * lt + lf * lt * math.cos(k)) / (lf * lf + lt * lt + 2 * lf * lt * math.cos(k))
        theta_dot = float(Jth.dot(vp))
        H = self._H0[st] - dhd[:, None] * Jth            # np.outer(dhd, Jth): the same products
        tdj = geo.theta_dot_jacobian_times_v(q, vp, st)
        b = H.dot(X[:NV, 4]).tolist()
        # + drift, drift = -ddhd theta_dot^2 - dhd (Jdot_theta v)
        Lf2 = [b[i] + (-ddhd_values[i] * theta_dot * theta_dot - dhd_values[i] * tdj) for i in range(4)]
        return H.dot(X[:NV, :4]), Lf2, H, vp


def solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A x = b by LAPACK dgesv (np.linalg.solve's checks cost more than the solve at this size).

    Raises:
        numpy.linalg.LinAlgError: A is singular.
    """
    _, _, x, info = lapack.dgesv(A, b)
    if info != 0:
        raise np.linalg.LinAlgError(f"singular matrix (dgesv info {info})")
    return x
