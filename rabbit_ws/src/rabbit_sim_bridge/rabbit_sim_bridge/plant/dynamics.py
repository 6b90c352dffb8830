"""The plant's equations of motion in one contact mode, evaluated fast.

    D_e(q) qdd + C_e(q, qd) qd + G_e(q) = Gamma + E(q)^T F                 (seed eq. 1)
    E_c qdd + Edot_c qd = 0   for the constrained foot coordinates          (seed eq. 3)

This is the same physics as :func:`rabbit_description.dynamics.constrained_dynamics`
(the shared reference, which a test compares against), arranged for speed: one
``computeAllTerms`` pass per state gives D_e, C_e qd + G_e and every Jacobian, and
Pinocchio's contact solver does the KKT system in C++. RABBIT is planar and every
joint turns about +y, so a foot's Jacobian column for a revolute joint is
(r_z, -r_x) with r the joint-to-foot vector: the foot's position, its knee's position
and the foot's acceleration bias Edot qd follow from that Jacobian with no further
kinematics pass (the centripetal terms -sum r_k omega_k^2 of a planar chain).

Generalized forces ``tau`` passed in are the whole right-hand side Gamma: B u, gear
friction, pushes and (on compliant ground) the ground forces.
"""
from __future__ import annotations

import math
import struct
from typing import Callable

import numpy as np
import pinocchio as pin

from rabbit_description.linalg import solve, symmetric_from_upper
from rabbit_description.model import HIP, IPITCH, IX, IZ, KNEE, NV, RabbitModel
from rabbit_sim_bridge.plant.contact import ContactMode, FootMode
from rabbit_sim_bridge.plant.errors import PlantError

_LWA = pin.LOCAL_WORLD_ALIGNED
_array, _sqrt = np.array, math.sqrt
_crba, _nle, _joint_jacobians = pin.crba, pin.nonLinearEffects, pin.computeJointJacobians
_frame_jacobian, _forward_dynamics = pin.getFrameJacobian, pin.forwardDynamics
# Writing 7 or 2 floats into a preallocated float64 array: the same doubles as np.array(floats) (IEEE binary64
# in the machine's order, no conversion), at half its cost; for the inputs Pinocchio reads and does not keep.
_pack7, _pack2 = struct.Struct("=7d").pack_into, struct.Struct("=2d").pack_into


class StateTerms:
    """Torque-independent quantities at one state (q [m, rad], v [m/s, rad/s]).

    The foot Jacobians are taken from the dynamics' Pinocchio data on first use (re-running
    the kinematics if the data has since moved on to another state).
    """

    __slots__ = ("q", "v", "token", "_owner", "_jac", "_foot_vel", "_bias")

    def __init__(self, q: np.ndarray, v: np.ndarray, owner: "PlantDynamics", token: int) -> None:
        self.q = q
        self.v = v
        self.token = token
        self._owner = owner
        self._jac: list[np.ndarray | None] = [None, None]
        self._foot_vel: list[np.ndarray | None] = [None, None]
        self._bias: list[np.ndarray | None] = [None, None]

    def jacobian(self, leg: int) -> np.ndarray:
        """(2, 7) Jacobian of foot ``leg``'s (x, z), world-aligned."""
        J = self._jac[leg]
        if J is None:
            J = self._jac[leg] = self._owner.foot_jacobian(self, leg)
        return J

    def foot_position(self, leg: int) -> tuple[float, float]:
        """(x, z) of foot ``leg`` [m]: the hip plus the hip-to-foot vector read off the pitch column."""
        J = self.jacobian(leg)
        return self.q.item(IX) - J.item(1, IPITCH), self.q.item(IZ) + J.item(0, IPITCH)

    def knee_height(self, leg: int) -> float:
        """z of knee ``leg`` [m]: the foot minus the knee-to-foot vector (knee column)."""
        J = self.jacobian(leg)
        return self.q.item(IZ) + J.item(0, IPITCH) - J.item(0, KNEE[leg])

    def foot_velocity(self, leg: int) -> np.ndarray:
        """(vx, vz) of foot ``leg`` [m/s]."""
        fv = self._foot_vel[leg]
        if fv is None:
            fv = self._foot_vel[leg] = self.jacobian(leg).dot(self.v)   # .dot: the BLAS call of @, cheaper
        return fv

    def foot_bias(self, leg: int) -> np.ndarray:
        """Edot qd of foot ``leg`` [m/s^2]: the foot's acceleration when qdd = 0."""
        b = self._bias[leg]
        if b is None:
            b = self._bias[leg] = foot_bias(self.jacobian(leg), self.v, leg)
        return b


def foot_bias(J: np.ndarray, v: np.ndarray, leg: int) -> np.ndarray:
    """Edot qd [m/s^2] of foot ``leg`` from its (2, 7) Jacobian ``J`` and the velocity ``v``.

    r_hip->foot = (-J[1,hip], J[0,hip]) and r_knee->foot = (-J[1,knee], J[0,knee]); the
    centripetal acceleration of the planar chain is
    -(r_hip->knee wf^2 + r_knee->foot wt^2) = -(r_hip->foot wf^2 + r_knee->foot (wt^2 - wf^2)).
    """
    hip, knee = HIP[leg], KNEE[leg]
    w_femur = v.item(IPITCH) + v.item(hip)          # absolute angular rates [rad/s]
    w_tibia = w_femur + v.item(knee)
    wf2 = w_femur * w_femur
    dw2 = w_tibia * w_tibia - wf2
    return np.array((J.item(1, hip) * wf2 + J.item(1, knee) * dw2,
                     -(J.item(0, hip) * wf2 + J.item(0, knee) * dw2)))


class StickingStages:
    """The RK4 stages of single support with foot ``leg`` sticking, with or without gear friction, the generalized
    motor force ``motor`` (7,) held: ``stage(q, v)`` is :meth:`PlantDynamics.stage_acceleration` with
    ``JointFriction.generalized_force`` and :func:`foot_bias` inlined, on floats; ``end(q, v)`` is
    ``evaluate`` + ``solve`` at the step's end. The same Pinocchio calls and the same arithmetic in the
    same order, so the same results, without the per-stage Python calls.

    The object depends on the torque only through ``motor``: :meth:`set_motor` gives it the next period's
    (the plant keeps one per contact mode instead of building one every period)."""

    __slots__ = ("dyn", "leg", "_hip", "_knee", "_frame", "_f", "_motor", "_friction", "_q", "_v", "_tau_buf", "_gamma")

    def __init__(self, dyn: "PlantDynamics", leg: int, friction, motor: tuple) -> None:
        self.dyn = dyn
        self.leg = leg
        self._hip, self._knee = HIP[leg], KNEE[leg]
        self._frame = dyn._feet[leg]
        self._f = (*friction.viscous_nms, *friction.coulomb_nm, friction._eps2)
        self._motor = motor
        self._friction = bool(friction.enabled)
        # The stages' inputs to Pinocchio, rewritten at each stage (_pack7/_pack2): q, v, tau, gamma.
        self._q, self._v, self._tau_buf, self._gamma = np.empty(7), np.empty(7), np.empty(7), np.empty(2)

    def set_motor(self, motor: tuple) -> None:
        """Hold the generalized motor force ``motor`` (7 floats: B u, plus any base force) from now on."""
        self._motor = motor

    def _tau(self, vl) -> np.ndarray:
        """JointFriction.generalized_force(motor, v) from the floats of v (the same expressions as inlined in
        :meth:`__call__`), in this object's tau array (Pinocchio reads it and keeps nothing)."""
        tau = self._tau_buf
        if not self._friction:
            _pack7(tau, 0, *self._motor)
            return tau
        _, _, _, w0, w1, w2, w3 = vl
        c0, c1, c2, c3, s0, s1, s2, s3, e = self._f
        b0, b1, b2, b3, b4, b5, b6 = self._motor
        _pack7(tau, 0, b0, b1, b2,
               b3 - c0 * w0 - s0 * w0 / _sqrt(w0 * w0 + e),
               b4 - c1 * w1 - s1 * w1 / _sqrt(w1 * w1 + e),
               b5 - c2 * w2 - s2 * w2 / _sqrt(w2 * w2 + e),
               b6 - c3 * w3 - s3 * w3 / _sqrt(w3 * w3 + e))
        return tau

    def solve(self, terms: "StateTerms") -> tuple[np.ndarray, np.ndarray]:
        """(qdd, forces) at ``terms`` with this torque: the generalized force, then
        :meth:`PlantDynamics.solve` (the same calls)."""
        dyn = self.dyn
        tau = self._tau(terms.v.tolist())
        leg = self.leg
        J, gamma = terms.jacobian(leg), terms.foot_bias(leg)
        if terms.token != dyn._token:   # dyn._make_current(terms): forwardDynamics needs the data at terms
            dyn._make_current(terms)
        d = dyn._data
        qdd = _forward_dynamics(dyn._model, d, tau, J, gamma).copy()
        forces = np.zeros((2, 2))
        forces[leg] = d.lambda_c
        return qdd, forces

    def __call__(self, ql, vl) -> list:
        """qdd at an RK4 stage (floats in, floats out): crba, nle, the joint Jacobians and the foot's at (q, v),
        the generalized force with friction (:meth:`_tau`), the foot's bias (:meth:`_bias`), then the
        constrained forward dynamics. Written out in one body (this runs three times a step); q, v, tau and
        gamma go to Pinocchio in this object's own arrays (the same doubles as fresh ones: ``_pack7``)."""
        dyn = self.dyn
        m, d = dyn._model, dyn._data
        q, v, tau, gamma = self._q, self._v, self._tau_buf, self._gamma
        _pack7(q, 0, *ql)
        _pack7(v, 0, *vl)
        dyn._token += 1
        _crba(m, d, q)
        _nle(m, d, q, v)
        _joint_jacobians(m, d, q)
        J = _frame_jacobian(m, d, self._frame, _LWA)[0:3:2]
        b0, b1, b2, b3, b4, b5, b6 = motor = self._motor
        if self._friction:   # _tau(vl)
            _, _, _, w0, w1, w2, w3 = vl
            c0, c1, c2, c3, s0, s1, s2, s3, e = self._f
            _pack7(tau, 0, b0, b1, b2,
                   b3 - c0 * w0 - s0 * w0 / _sqrt(w0 * w0 + e),
                   b4 - c1 * w1 - s1 * w1 / _sqrt(w1 * w1 + e),
                   b5 - c2 * w2 - s2 * w2 / _sqrt(w2 * w2 + e),
                   b6 - c3 * w3 - s3 * w3 / _sqrt(w3 * w3 + e))
        else:
            _pack7(tau, 0, *motor)
        _pack2(gamma, 0, *self._bias(J, vl))
        return _forward_dynamics(m, d, tau, J, gamma).tolist()

    def _bias(self, J: np.ndarray, vl) -> tuple:
        """:func:`foot_bias` (J, v, leg) on floats: the foot's gamma = -Jdot v, (x, z) [m/s^2]."""
        hip, knee = self._hip, self._knee
        j0, j1 = J.tolist()
        w_femur = vl[IPITCH] + vl[hip]
        w_tibia = w_femur + vl[knee]
        wf2 = w_femur * w_femur
        dw2 = w_tibia * w_tibia - wf2
        return j1[hip] * wf2 + j1[knee] * dw2, -(j0[hip] * wf2 + j0[knee] * dw2)

    def end(self, ql, vl) -> tuple["StateTerms", np.ndarray, np.ndarray]:
        """(terms, qdd, forces) at the end of the step: ``evaluate(q, v)`` and ``solve(terms, tau, mode)``;
        the arithmetic of :meth:`__call__`, keeping the state's terms (its foot Jacobian and bias) and the forces."""
        dyn = self.dyn
        m, d = dyn._model, dyn._data
        q, v = _array(ql), _array(vl)
        dyn._token += 1
        _crba(m, d, q)
        _nle(m, d, q, v)
        _joint_jacobians(m, d, q)
        J = _frame_jacobian(m, d, self._frame, _LWA)[0:3:2]
        tau = self._tau(vl)
        gamma = _array(self._bias(J, vl))
        leg = self.leg
        terms = StateTerms(q, v, dyn, dyn._token)
        terms._jac[leg] = J
        terms._bias[leg] = gamma
        qdd = _forward_dynamics(m, d, tau, J, gamma).copy()
        forces = np.zeros((2, 2))
        forces[leg] = d.lambda_c
        return terms, qdd, forces


class PlantDynamics:
    """Accelerations and ground reaction forces of RABBIT in a given contact mode."""

    def __init__(self, rabbit: RabbitModel, *, friction_coefficient: float) -> None:
        self.rabbit = rabbit
        self.friction_coefficient = float(friction_coefficient)
        self._model = rabbit.model
        self._data = rabbit.create_data()
        self._feet = rabbit.foot_frame
        self._token = 0

    # ---- state evaluation -------------------------------------------------------------
    def evaluate(self, q: np.ndarray, v: np.ndarray) -> StateTerms:
        """Compute D_e (CRBA), C_e qd + G_e and the joint Jacobians at (q, v)."""
        self._token += 1
        self._compute(q, v)
        return StateTerms(q, v, self, self._token)

    def _compute(self, q: np.ndarray, v: np.ndarray) -> None:
        m, d = self._model, self._data
        pin.crba(m, d, q)
        pin.nonLinearEffects(m, d, q, v)
        pin.computeJointJacobians(m, d, q)

    def stage_acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, mode: ContactMode) -> np.ndarray:
        """qdd alone at (q, v) (an RK4 stage: no forces, nothing kept), feet sticking or free."""
        if mode.sliding:
            return self.solve(self.evaluate(q, v), tau, mode)[0]
        self._token += 1
        m, d = self._model, self._data
        self._compute(q, v)
        stuck = mode.stuck
        if not stuck:
            pin.cholesky.decompose(m, d)
            return pin.cholesky.solve(m, d, tau - d.nle)
        if len(stuck) == 1:
            i = stuck[0]
            J = pin.getFrameJacobian(m, d, self._feet[i], _LWA)[0:3:2]
            return pin.forwardDynamics(m, d, tau, J, foot_bias(J, v, i)).copy()
        J0 = pin.getFrameJacobian(m, d, self._feet[0], _LWA)[0:3:2]
        J1 = pin.getFrameJacobian(m, d, self._feet[1], _LWA)[0:3:2]
        gamma = np.concatenate((foot_bias(J0, v, 0), foot_bias(J1, v, 1)))
        return pin.forwardDynamics(m, d, tau, np.vstack((J0, J1)), gamma).copy()

    def stage_accelerator(self, mode: ContactMode, friction, motor: tuple
                          ) -> "Callable[[np.ndarray, np.ndarray], np.ndarray]":
        """a(q, v) of an RK4 stage with the generalized force ``friction.generalized_force(motor, v)``:
        :meth:`stage_acceleration`."""
        def accel(q: np.ndarray, v: np.ndarray) -> np.ndarray:
            return self.stage_acceleration(q, v, friction.generalized_force(motor, v), mode)
        return accel

    def stage_accelerator_values(self, mode: ContactMode, friction, motor: tuple) -> "StickingStages | None":
        """:meth:`stage_accelerator` on floats, for single support with the foot sticking (walking's
        every stage; :class:`StickingStages`); None otherwise."""
        stuck = mode.stuck
        if mode.sliding or len(stuck) != 1:
            return None
        return StickingStages(self, stuck[0], friction, motor)

    def _make_current(self, terms: StateTerms) -> None:
        if terms.token != self._token:
            self._token += 1
            self._compute(terms.q, terms.v)
            terms.token = self._token

    def foot_jacobian(self, terms: StateTerms, leg: int) -> np.ndarray:
        """(2, 7) (x, z) Jacobian of foot ``leg`` at ``terms``."""
        self._make_current(terms)
        return pin.getFrameJacobian(self._model, self._data, self._feet[leg], _LWA)[0:3:2]

    def mass_matrix(self, terms: StateTerms) -> np.ndarray:
        """D_e at ``terms`` (7x7, symmetric, with rotor inertia)."""
        self._make_current(terms)
        return symmetric_from_upper(self._data.M)

    def nonlinear_effects(self, terms: StateTerms) -> np.ndarray:
        self._make_current(terms)
        return self._data.nle.copy()

    # ---- solving ------------------------------------------------------------------------
    def solve(self, terms: StateTerms, tau: np.ndarray, mode: ContactMode) -> tuple[np.ndarray, np.ndarray]:
        """(qdd (7,), forces (2, 2)) with row i = (F_T, F_N) [N] on foot i (zero when free)."""
        self._make_current(terms)
        m, d = self._model, self._data
        forces = np.zeros((2, 2))
        if mode.sliding:
            return self._solve_sliding(terms, tau, mode)
        stuck = mode.stuck
        if not stuck:
            pin.cholesky.decompose(m, d)
            return pin.cholesky.solve(m, d, tau - d.nle), forces
        if len(stuck) == 1:
            i = stuck[0]
            J, gamma = terms.jacobian(i), terms.foot_bias(i)
            self._make_current(terms)
            qdd = pin.forwardDynamics(m, d, tau, J, gamma).copy()
            forces[i] = d.lambda_c
        else:
            J = np.vstack((terms.jacobian(0), terms.jacobian(1)))
            gamma = np.concatenate((terms.foot_bias(0), terms.foot_bias(1)))
            self._make_current(terms)
            qdd = pin.forwardDynamics(m, d, tau, J, gamma).copy()
            forces[:] = d.lambda_c.reshape(2, 2)
        return qdd, forces

    def _solve_sliding(self, terms: StateTerms, tau: np.ndarray, mode: ContactMode) -> tuple[np.ndarray, np.ndarray]:
        # Sliding feet: only z is constrained; the force acts along (n - mu s t), F_T = -mu s F_N.
        rows, force_dirs, rhs_c = [], [], []
        for i in mode.grounded:
            J, bias = terms.jacobian(i), terms.foot_bias(i)
            if mode.feet[i] is FootMode.STICK:
                rows += [J[0], J[1]]
                force_dirs += [J[0], J[1]]
                rhs_c += [-bias[0], -bias[1]]
            else:
                rows.append(J[1])
                force_dirs.append(J[1] - self.friction_coefficient * mode.slide_dir[i] * J[0])
                rhs_c.append(-bias[1])
        n = len(rows)
        K = np.zeros((NV + n, NV + n))
        K[:NV, :NV] = self.mass_matrix(terms)
        K[:NV, NV:] = -np.array(force_dirs).T
        K[NV:, :NV] = np.array(rows)
        sol = self._kkt_solve(K, np.concatenate((tau - self._data.nle, rhs_c)), mode)
        forces = np.zeros((2, 2))
        k = NV
        for i in mode.grounded:
            if mode.feet[i] is FootMode.STICK:
                forces[i] = sol[k:k + 2]
                k += 2
            else:
                forces[i] = (-self.friction_coefficient * mode.slide_dir[i] * sol[k], sol[k])
                k += 1
        return sol[:NV], forces

    @staticmethod
    def _kkt_solve(K: np.ndarray, rhs: np.ndarray, mode: ContactMode) -> np.ndarray:
        try:
            return solve(K, rhs)
        except np.linalg.LinAlgError:
            raise PlantError(f"the contact problem ({mode.describe()}) is singular: the constrained feet's "
                             "Jacobian has lost rank") from None

    # ---- constraint drift ---------------------------------------------------------------
    @staticmethod
    def _constraint_rows(terms: StateTerms, mode: ContactMode, anchors_x: tuple[float, float]):
        rows, residual, vel = [], [], []
        for i in mode.grounded:
            J = terms.jacobian(i)
            x, z = terms.foot_position(i)
            fv = terms.foot_velocity(i)
            if mode.feet[i] is FootMode.STICK:
                rows += [J[0], J[1]]
                residual += [anchors_x[i] - x, -z]
                vel += [fv[0], fv[1]]
            else:
                rows.append(J[1])
                residual.append(-z)
                vel.append(fv[1])
        return np.array(rows), np.array(residual), np.array(vel)

    def drift(self, terms: StateTerms, mode: ContactMode, anchors_x: tuple[float, float]) -> tuple[float, float]:
        """Largest contact-point position [m] and velocity [m/s] error of the grounded feet."""
        pos = vel = 0.0
        for i in mode.grounded:
            x, z = terms.foot_position(i)
            vx, vz = terms.foot_velocity(i).tolist()
            if mode.feet[i] is FootMode.STICK:
                pos = max(pos, abs(x - anchors_x[i]), abs(z))
                vel = max(vel, abs(vx), abs(vz))
            else:
                pos, vel = max(pos, abs(z)), max(vel, abs(vz))
        return pos, vel

    def project(self, q: np.ndarray, v: np.ndarray, mode: ContactMode,
                anchors_x: tuple[float, float]) -> tuple[np.ndarray, np.ndarray, StateTerms]:
        """Put (q, v) back on the contact manifold: grounded feet at z = 0 (stuck ones at their
        anchors) with zero constrained velocity. Positions by minimum-norm Gauss-Newton, velocities
        by the kinetic-energy-metric projection v - D^-1 E^T (E D^-1 E^T)^-1 E v."""
        terms = self.evaluate(q, v)
        if not mode.grounded:
            return q, v, terms
        rows = None   # the rows at terms, once computed
        for _ in range(4):
            rows = self._constraint_rows(terms, mode, anchors_x)
            C, residual, _ = rows
            if all(abs(r) < 1e-15 for r in residual.tolist()):   # max |r| < 1e-15 (a NaN is not)
                break
            q = q + C.T @ solve(C @ C.T, residual)
            terms = self.evaluate(q, v)
            rows = None
        C, _, vel = rows if rows is not None else self._constraint_rows(terms, mode, anchors_x)
        Minv_Ct = solve(self.mass_matrix(terms), C.T)
        v = v - Minv_Ct @ solve(C @ Minv_Ct, vel)
        return q, v, self.evaluate(q, v)
