"""The swing-phase zero dynamics of RABBIT on the constraint surface Z (seed eq. 13, 15).

With the stance foot pinned and y = 0, the seven-DOF model (seed eq. 1/3)

    D_e a + C_e v + G_e = B u + J_st^T F,     v = q' theta_dot,  a = q' theta_ddot + q'' theta_dot^2

is seven equations in seven unknowns (u: 4 torques, F: 2 ground forces, theta_ddot).
Since C_e v is quadratic in v, its solution is affine in theta_dot^2:

    [B | J_st^T | -D_e q'] (u, F, theta_ddot) = (D_e q'' + C_e(q, q') q') theta_dot^2 + G_e,

so u*(theta, theta_dot) = u2(theta) theta_dot^2 + u0(theta) (the constraint torques of
seed eq. 13 / Appendix), likewise F and theta_ddot. The same motion, written with the
angular momentum about the stance foot sigma = I(theta) theta_dot, is the seed's
eq. (15): theta_dot = sigma / I, sigma_dot = m g x_c(theta).

I(theta) = w^T D_e q' with w the rigid rotation of the whole robot about the stance
foot (pitch +1, hip moving as (z, -x) relative to the foot): the generalized momentum
of the unactuated direction, i.e. the angular momentum about the foot. The reflected
rotor inertia (armature, on the relative joints) does not enter it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rabbit_description.model import ACTUATED, B, IPITCH, IX, IZ, NV, RabbitModel
from rabbit_control.hzd.outputs import VirtualLegGeometry, h0_indices
from rabbit_control.hzd.surface import SurfacePoints, surface_points


@dataclass(frozen=True)
class SurfaceDynamics:
    """Model terms on Z at the N points of ``points`` (nominal, frictionless model)."""

    points: SurfacePoints
    inertia: np.ndarray      # (N,) I(theta) [kg m^2]: sigma = I theta_dot (seed eq. 15)
    com_x: np.ndarray        # (N,) x_c(theta) [m], CoM ahead of the stance foot
    u2: np.ndarray           # (N, 4) [N m s^2]: u* = u2 theta_dot^2 + u0, actuated order h0 (st hip, st knee, sw hip, sw knee)
    u0: np.ndarray           # (N, 4) [N m]
    f2: np.ndarray           # (N, 2) [N s^2]: stance-foot force (F_T, F_N) = f2 theta_dot^2 + f0
    f0: np.ndarray           # (N, 2) [N]
    acc2: np.ndarray         # (N,) [1]: theta_ddot = acc2 theta_dot^2 + acc0
    acc0: np.ndarray         # (N,) [rad/s^2]
    swing_foot: np.ndarray   # (N, 2) swing foot (x, z) [m]
    swing_foot_rate: np.ndarray  # (N, 2) d(x, z)/d theta of the swing foot [m/rad]
    mass_kg: float
    gravity_mps2: float

    def constraint_torque(self, theta_dot: np.ndarray) -> np.ndarray:
        """u* (N, 4) [N m] at theta_dot (N,) [rad/s] (seed eq. 13)."""
        return self.u2 * np.asarray(theta_dot)[:, None] ** 2 + self.u0

    def ground_force(self, theta_dot: np.ndarray) -> np.ndarray:
        """(N, 2) stance-foot reaction (F_T, F_N) [N] (seed eq. 3)."""
        return self.f2 * np.asarray(theta_dot)[:, None] ** 2 + self.f0

    def theta_ddot(self, theta_dot: np.ndarray) -> np.ndarray:
        return self.acc2 * np.asarray(theta_dot) ** 2 + self.acc0


def rotation_about_point(q: np.ndarray, point_xz: np.ndarray) -> np.ndarray:
    """(7,) generalized velocity of a unit-rate rigid rotation of the robot about ``point_xz``."""
    w = np.zeros(NV)
    w[IX] = q[IZ] - point_xz[1]
    w[IZ] = -(q[IX] - point_xz[0])
    w[IPITCH] = 1.0
    return w


def surface_dynamics(rabbit: RabbitModel, data, points: SurfacePoints) -> SurfaceDynamics:
    """Evaluate I, x_c and the affine forms of u*, F, theta_ddot at every point of ``points``."""
    n, st = points.n, points.stance
    sw = 1 - st
    foot = np.array([points.foot_x_m, 0.0])
    A = np.empty((n, NV, NV))
    rhs = np.empty((n, NV, 2))
    inertia = np.empty(n)
    com_x = np.empty(n)
    swing = np.empty((n, 2))
    swing_rate = np.empty((n, 2))
    A[:, :, :4] = B
    for j in range(n):
        q, dq, ddq = points.q[j], points.dq[j], points.ddq[j]
        D = rabbit.mass_matrix(data, q)
        g = rabbit.gravity(data, q)
        cv = rabbit.nonlinear_effects(data, q, dq) - g
        J = rabbit.foot_jacobian(data, q, st)
        Ddq = D @ dq
        A[j, :, 4:6] = J.T
        A[j, :, 6] = -Ddq
        rhs[j, :, 0] = D @ ddq + cv
        rhs[j, :, 1] = g
        inertia[j] = rotation_about_point(q, foot) @ Ddq
        com_x[j] = rabbit.center_of_mass(data, q)[0] - foot[0]
        swing[j] = rabbit.foot_position(data, q, sw)
        swing_rate[j] = rabbit.foot_jacobian(data, q, sw) @ dq
    sol = np.linalg.solve(A, rhs)  # (n, 7, 2)
    to_h0 = [ACTUATED.index(i) for i in h0_indices(st)]  # URDF actuated order -> stance/swing order
    return SurfaceDynamics(
        points=points, inertia=inertia, com_x=com_x,
        u2=sol[:, to_h0, 0], u0=sol[:, to_h0, 1], f2=sol[:, 4:6, 0], f0=sol[:, 4:6, 1],
        acc2=sol[:, 6, 0], acc0=sol[:, 6, 1], swing_foot=swing, swing_foot_rate=swing_rate,
        mass_kg=rabbit.total_mass_kg, gravity_mps2=rabbit.params.gravity_mps2)


class ZeroDynamics:
    """The swing-phase zero dynamics at any theta: theta_dot = sigma/I, sigma_dot = m g x_c (seed eq. 15)."""

    def __init__(self, rabbit: RabbitModel, alpha: np.ndarray, theta_plus: float, theta_minus: float) -> None:
        self.rabbit = rabbit
        self.data = rabbit.create_data()
        self.geometry = VirtualLegGeometry(rabbit.params.femur.length_m, rabbit.params.tibia.length_m)
        self.alpha = np.asarray(alpha, dtype=float)
        self.theta_plus = float(theta_plus)
        self.theta_minus = float(theta_minus)

    def terms(self, theta: np.ndarray) -> SurfaceDynamics:
        pts = surface_points(self.geometry, self.alpha, self.theta_plus, self.theta_minus, theta)
        return surface_dynamics(self.rabbit, self.data, pts)

    def rhs(self, t: float, z: np.ndarray) -> np.ndarray:
        """d/dt (theta [rad], sigma [kg m^2/s]); ``t`` [s] unused (time invariant)."""
        d = self.terms(np.array([z[0]]))
        return np.array([z[1] / d.inertia[0], d.mass_kg * d.gravity_mps2 * d.com_x[0]])
