"""The state estimator core: measured angles and rates plus the stance leg in, RABBIT's
full hybrid state out (topic /rabbit/state, rabbit_msgs/HybridState).

The hardware measures the torso pitch and the four joint angles; the hip position is
not measured directly (the boom gives a redundant, less accurate one). With the stance
foot pinned (seed eq. 2-3: single support, no slip) the hip follows from kinematics:

    (x_hip, z_hip) = anchor - (foot_st - hip)(pitch, hip_st, knee_st)
    (vx_hip, vz_hip) = -J_foot,angles(q) qdot_angles          (the stance foot's velocity is zero)

The *anchor* is where the stance foot is pinned. It is kept between steps: when the
stance leg changes, the new stance foot's position, computed with the old stance foot
still pinned, becomes the new anchor; its height is set to the ground plane z = 0
(``anchor_on_ground``: the ground is flat, so the swing foot is on it at touchdown and
kinematic height errors do not accumulate over steps), its x is kept, so the walked
distance is dead-reckoned. The first anchor's x makes the hip's x equal the boom's
(``initial_anchor_from_boom``) or is ``initial_anchor_x_m``.

With no stance leg (standing, double support, ``stance_leg`` = LEG_NONE) the estimator
pins the *front* foot (:func:`rabbit_control.commutation.legs.front_leg`, with
hysteresis): the leg that becomes the first stance leg when walking starts, so theta,
sigma and the anchor run on continuously into the walk. theta and sigma are always
about the pinned (reference) foot; ``swing_foot`` is the other foot.

``valid`` is false, with ``reason``, when the input is stale (cycle not after the last),
non-finite (a velocity the driver could not yet estimate is NaN), or inconsistent: the
boom's hip height differs from the kinematic one by more than
``boom_height_tolerance_m`` (a stance foot that is not on the ground, a drifting
encoder), or the other foot is more than ``ground_penetration_tolerance_m`` below the
ground (the wrong leg is taken as stance). A stale or non-finite input repeats the last
valid values, an inconsistent one carries what was computed; either way consumers must
not act on an invalid estimate.

Sensor faults (rabbit_control.supervision.faults.TorsoBoomCheck): in single support the boom's
hip height and the kinematic one are fitted as ``boom - kinematic = b + (hip x - foot x) delta``;
a torso-encoder error ``delta`` beyond ``torso_fault_tolerance_rad`` or a boom offset ``b`` beyond
``boom_fault_tolerance_m``, for ``fault_persistence_samples`` fits, is declared
(``Estimator.faults``) and every later estimate carries ``sensor_fault`` (the fault's name:
degraded); an inconsistent estimate then names that fault instead of "wrong stance leg?".
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np
import pinocchio as pin

from rabbit_control.commutation.legs import LEG_LEFT, LEG_NONE, LEG_RIGHT, front_leg
from rabbit_runtime.settings import setting, validate_config
from rabbit_control.errors import InputError
from rabbit_control.hzd.outputs import VirtualLegGeometry
from rabbit_control.supervision.faults import TorsoBoomCheck
from rabbit_description.model import IX, IZ, NQ, RabbitModel



@dataclass(frozen=True)
class EstimatorConfig:
    initial_anchor_from_boom: bool = setting(True, "bool",
                                             "first anchor x puts the hip at the boom's x (else initial_anchor_x_m)")
    initial_anchor_x_m: float = setting(0.0, "m", "x of the first pinned foot when not taken from the boom", lo=-1e6, hi=1e6)
    anchor_on_ground: bool = setting(True, "bool", "at a leg switch, put the new anchor on the ground plane z = 0")
    front_leg_hysteresis_rad: float = setting(0.02, "rad", "standing: the other foot must be this much further "
                                              "ahead to become the reference",
                                              lo=0.0, hi=0.5)
    check_boom_consistency: bool = setting(True, "bool", "invalidate when the boom and kinematic hip heights disagree")
    boom_height_tolerance_m: float = setting(0.10, "m", "largest accepted |boom - kinematic| hip height", lo=1e-3, hi=1.0)
    ground_penetration_tolerance_m: float = setting(0.05, "m", "largest accepted depth of the other foot below the ground",
                                                    lo=1e-3, hi=1.0)
    # Sensor-fault detection, boom vs kinematic hip height (supervision.faults.TorsoBoomCheck). Chosen against the
    # quantisation and the nominal walk: the boom's height quantum is 3 m x 2 pi/20000 = 0.94 mm (+-0.47 mm), the
    # kinematic height's ~0.8 m x 0.77 mrad = 0.6 mm; on the nominal 30-step walk (walk_0p75, push start) the
    # single-support disagreement has 0.32 mm rms, 3 mm peaks at touchdown (the old foot is still pinned for the
    # debounce), and the fit stays within |delta| < 1 mrad, |b| < 1 mm (a test: both below 1/4 of the
    # tolerances). 10 mrad (13 torso counts) is ~10x the nominal fit, a third of the study's +-0.03 rad biases,
    # and reached by the seed-like drift of 0.02 rad/s in 0.5 s while that walk falls after ~7 s; 5 mm is ~5 boom
    # counts. Window: 200 samples (0.3 s, ~0.6 of a step) so the stance foot sweeps from ahead of the hip to behind
    # it within it; the fit decides only with a regressor spread (rms) >= 3 cm. Persistence 10 fits (15 ms).
    check_sensor_faults: bool = setting(True, "bool", "detect torso-encoder and boom faults from the boom vs kinematic "
                                        "hip height in single support")
    torso_fault_tolerance_rad: float = setting(0.01, "rad", "fitted torso-encoder error above this, persisting, "
                                               "is a torso-encoder fault", lo=1e-4, hi=1.0)
    boom_fault_tolerance_m: float = setting(0.005, "m", "fitted boom hip-height offset above this, persisting, is a "
                                            "boom pitch encoder fault", lo=1e-4, hi=1.0)
    fault_fit_window_samples: int = setting(200, "samples", "forgetting window of the boom/kinematic fit",
                                            lo=10, hi=100000, integer=True)
    fault_fit_min_spread_m: float = setting(0.03, "m", "rms spread of (hip x - stance foot x) in the window needed "
                                            "before the fit decides", lo=1e-3, hi=1.0)
    fault_persistence_samples: int = setting(10, "samples", "consecutive fits beyond a tolerance that declare the "
                                             "fault", lo=1, hi=100000, integer=True)

    def __post_init__(self) -> None:
        validate_config(self)


@dataclass(frozen=True)
class StateEstimate:
    """One sample's hybrid state; the fields of rabbit_msgs/HybridState (plus a few diagnostics)."""

    cycle: int
    t_s: float
    stance_leg: int               # the leg given as stance (0, 1) or LEG_NONE
    reference_leg: int            # the leg pinned for this estimate (the stance leg, or the front leg)
    q: np.ndarray                 # (7,) [m, m, rad x 5]
    v: np.ndarray                 # (7,) [m/s, m/s, rad/s x 5]
    theta: float                  # virtual-leg angle of the reference leg [rad]
    theta_dot: float              # [rad/s]
    sigma: float                  # angular momentum about the reference foot [kg m^2/s] (seed eq. 15)
    com: np.ndarray               # (2,) [m]
    com_velocity: np.ndarray      # (2,) [m/s]
    hip: np.ndarray               # (2,) [m]
    hip_velocity: np.ndarray      # (2,) [m/s]
    swing_foot: np.ndarray        # (2,) the other foot [m]
    swing_foot_velocity: np.ndarray  # (2,) [m/s]
    anchor: np.ndarray            # (2,) where the reference foot is pinned [m]
    boom_height_error: float      # boom hip height - kinematic hip height [m]
    valid: bool
    reason: str                   # why not valid ('' when valid)
    leg_switches: int             # anchor changes since start
    invalid_count: int            # invalid estimates since start
    sensor_fault: str = ""        # a declared sensor fault degrading the estimate ('' = none; supervision.faults)


def _frozen(a: np.ndarray) -> np.ndarray:
    """A read-only copy (views into Pinocchio's Data or the estimator's buffers must not leak)."""
    a = a.copy()
    a.flags.writeable = False
    return a


_F64 = np.dtype(float)
_LWA = pin.LOCAL_WORLD_ALIGNED
_new = object.__new__
_set = object.__setattr__
_update_frame = pin.updateFramePlacement
_joint_jacobians = pin.computeJointJacobians
_frame_jacobian = pin.getFrameJacobian
_frame_velocity = pin.getFrameVelocity
_centroidal = pin.computeCentroidalMomentum


def _finite(values: list, arr: np.ndarray) -> bool:
    """np.all(np.isfinite(arr)), decided by the sum of the values when it is finite (then every value is)."""
    return math.isfinite(sum(values)) or bool(np.all(np.isfinite(arr)))


class Estimator:
    """Hybrid-state estimation with the stance foot pinned at its touchdown point."""

    def __init__(self, rabbit: RabbitModel, config: Optional[EstimatorConfig] = None) -> None:
        self.rabbit = rabbit
        self.config = config if config is not None else EstimatorConfig()
        self.data = rabbit.create_data()
        self.geometry = VirtualLegGeometry(rabbit.params.femur.length_m, rabbit.params.tibia.length_m)
        self._q = np.zeros(NQ)
        self._v = np.zeros(NQ)
        self._v_angles = self._v[2:]                  # a view the per-cycle step writes through
        self._frames = tuple(int(f) for f in rabbit.foot_frame)
        self.reset()

    def _new_fault_check(self) -> None:
        c = self.config
        self.sensor_check = TorsoBoomCheck(window_samples=c.fault_fit_window_samples,
                                           tol_rad=c.torso_fault_tolerance_rad, tol_m=c.boom_fault_tolerance_m,
                                           persistence=c.fault_persistence_samples,
                                           min_spread_m=c.fault_fit_min_spread_m)
        self.faults = self.sensor_check.faults     # every SensorFault declared, in order (a rare event)
        self._check_faults = bool(c.check_sensor_faults)

    def __getstate__(self) -> dict:
        # a copy (copy.deepcopy, pickle) would turn the view into an array of its own: rebuilt instead
        return {k: v for k, v in self.__dict__.items() if k != "_v_angles"}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._v_angles = self._v[2:]

    def reset(self) -> None:
        """Forget the anchor and the history (next sample starts afresh)."""
        self._anchor: Optional[np.ndarray] = None
        self._anchor_xz: Optional[tuple] = None       # the anchor as floats (the step's arithmetic)
        self._anchor_leg: Optional[int] = None
        self._last_cycle: Optional[int] = None
        self._last: Optional[StateEstimate] = None
        self.leg_switches = 0
        self.invalid_count = 0
        self._new_fault_check()

    # ---- the per-cycle step ---------------------------------------------------------
    def step(self, t_s: float, cycle: int, position: np.ndarray, velocity: np.ndarray,
             stance_leg: Optional[int]) -> StateEstimate:
        """Estimate the state of sample ``cycle`` at ``t_s`` [s].

        Args:
            position: (7,) measured joint state in JOINT_NAMES order (the driver's
                JointState: base_x and base_z from the boom, pitch and the four joints).
            velocity: (7,) its rates (NaN where the driver has no estimate yet).
            stance_leg: 0 left, 1 right, or None / LEG_NONE (standing, double support).
        Raises:
            InputError: wrong shapes or a stance leg that is not 0, 1, None or LEG_NONE
                (a programming error of the caller; bad *values* give ``valid`` false).
        """
        pos = position if type(position) is np.ndarray and position.dtype == _F64 else np.asarray(position, dtype=float)
        vel = velocity if type(velocity) is np.ndarray and velocity.dtype == _F64 else np.asarray(velocity, dtype=float)
        if pos.shape != (NQ,) or vel.shape != (NQ,):
            raise InputError(f"estimator (cycle {cycle}): position and velocity must have 7 entries "
                             f"(JOINT_NAMES order), got {pos.shape} and {vel.shape}")
        if stance_leg not in (LEG_LEFT, LEG_RIGHT, LEG_NONE, None):
            raise InputError(f"estimator (cycle {cycle}): stance_leg must be 0, 1 or LEG_NONE, got {stance_leg!r}")
        st = LEG_NONE if stance_leg is None else int(stance_leg)
        if self._last_cycle is not None and cycle <= self._last_cycle:
            return self._invalid(t_s, cycle, st, f"stale input: cycle {cycle} is not after {self._last_cycle}")
        pl = pos.tolist()
        if not _finite(pl, pos):
            return self._invalid(t_s, cycle, st, "non-finite measured position")
        self._last_cycle = int(cycle)
        ref = st if st == LEG_LEFT or st == LEG_RIGHT else self._reference_leg(pl, st)
        qx, qz = self._pin_reference_foot(pos, pl, ref)
        vl = vel.tolist()
        va = vl[2:]
        if not _finite(va, vel[2:]):
            return self._invalid(t_s, cycle, st, "no velocity estimate (non-finite rates)")
        est = self._estimate(t_s, cycle, st, ref, pl, qx, qz, va)
        if est.valid:
            self._last = est
        return est

    # ---- pieces -----------------------------------------------------------------------
    def _reference_leg(self, pos, st: int) -> int:
        if st in (LEG_LEFT, LEG_RIGHT):
            return st
        return front_leg(self.geometry, pos, self._anchor_leg, self.config.front_leg_hysteresis_rad)

    def _pin_reference_foot(self, pos: np.ndarray, pl: list, ref: int) -> tuple[float, float]:
        """The base (x, z) that puts foot ``ref`` on the anchor (moving the anchor at a switch); the
        Pinocchio data is left with the kinematics and joint Jacobians of the base at the origin."""
        model, data, q = self.rabbit.model, self.data, self._q
        q[:] = pos
        q[IX] = 0.0
        q[IZ] = 0.0
        _joint_jacobians(model, data, q)
        t = _update_frame(model, data, self._frames[ref]).translation.tolist()   # foot - hip
        fx, fz = t[0], t[2]
        anchor = self._anchor_xz
        if anchor is None:
            x0 = pl[IX] + fx if self.config.initial_anchor_from_boom else self.config.initial_anchor_x_m
            anchor = self._anchor_xz = (x0, 0.0)
            self._anchor = np.array(anchor)
            self._anchor_leg = ref
        elif ref != self._anchor_leg:
            o = _update_frame(model, data, self._frames[self._anchor_leg]).translation.tolist()
            # new foot = hip + foot_rel, hip = anchor - old_rel
            anchor = (anchor[0] - o[0] + fx, 0.0 if self.config.anchor_on_ground else anchor[1] - o[2] + fz)
            self._anchor_xz = anchor
            self._anchor = np.array(anchor)
            self._anchor_leg = ref
            self.leg_switches += 1
        return anchor[0] - fx, anchor[1] - fz

    def _estimate(self, t_s: float, cycle: int, st: int, ref: int, pl: list, qx: float, qz: float,
                  va: list) -> StateEstimate:
        rabbit, model, data, q, v = self.rabbit, self.rabbit.model, self.data, self._q, self._v
        J = _frame_jacobian(model, data, self._frames[ref], _LWA)
        v_angles = self._v_angles
        v_angles[:] = va
        # seed eq. (3): the stance foot does not move. (-J) @ v as before, not -(J @ v): the product's
        # zero is +0.0, so the two differ in the sign of a zero rate.
        vx, vz = (-J[0:3:2, 2:]).dot(v_angles).tolist()     # .dot: the same BLAS call as @, cheaper
        v[IX] = vx
        v[IZ] = vz
        q[IX] = qx
        q[IZ] = qz
        # sigma: the angular momentum about the anchor (RabbitModel.angular_momentum_about, inlined)
        h = _centroidal(model, data, q, v).vector.tolist()     # (linear, angular) about the CoM
        c = data.com[0].tolist()
        m = rabbit.total_mass_kg
        ax, az = self._anchor_xz
        vc0, vc2 = h[0] / m, h[2] / m
        sigma = h[4] + m * ((c[2] - az) * vc0 - (c[0] - ax) * vc2)
        sw_frame = self._frames[1 - ref]
        sw = _update_frame(model, data, sw_frame).translation.tolist()
        swv = _frame_velocity(model, data, sw_frame, _LWA).linear.tolist()
        dx, dz = qx - ax, qz - az
        theta = math.atan2(dx, dz)
        theta_dot = (dz * vx - dx * vz) / (dx * dx + dz * dz)
        boom_err = pl[IZ] - qz
        check = self.sensor_check
        if self._check_faults and (st == LEG_LEFT or st == LEG_RIGHT):
            check.update(cycle, t_s, boom_err, dx)
        c_ = self.config
        if (c_.check_boom_consistency and abs(boom_err) > c_.boom_height_tolerance_m) or \
                sw[2] < -c_.ground_penetration_tolerance_m:
            reason = self._inconsistency(boom_err, sw[2])
            self.invalid_count += 1
        else:
            reason = ""
        # every vector of the estimate in one read-only block, handed out as views
        blk = np.array((qx, qz, *pl[2:], vx, vz, *va, c[0], c[2], vc0, vc2, sw[0], sw[2], swv[0], swv[2], ax, az))
        blk.setflags(write=False)
        q_out, v_out = blk[0:7], blk[7:14]
        est = _new(StateEstimate)
        _set(est, "__dict__", {
            "cycle": int(cycle), "t_s": float(t_s), "stance_leg": st, "reference_leg": ref, "q": q_out, "v": v_out,
            "theta": theta, "theta_dot": theta_dot, "sigma": sigma, "com": blk[14:16], "com_velocity": blk[16:18],
            "hip": blk[0:2], "hip_velocity": blk[7:9], "swing_foot": blk[18:20], "swing_foot_velocity": blk[20:22],
            "anchor": blk[22:24], "boom_height_error": boom_err, "valid": not reason, "reason": reason,
            "leg_switches": self.leg_switches, "invalid_count": self.invalid_count, "sensor_fault": check.active})
        return est

    def _inconsistency(self, boom_err: float, other_foot_z: float) -> str:
        c = self.config
        fault = self.sensor_check.active
        if fault:   # a declared sensor fault explains the inconsistency: name it, not the stance leg
            f = self.sensor_check.faults[0]
            cause = f" (sensor fault {fault} declared at cycle {f.cycle})"
        if c.check_boom_consistency and abs(boom_err) > c.boom_height_tolerance_m:
            return f"inconsistent: boom hip height differs from the kinematic one by {boom_err:+.3f} m" + \
                (cause if fault else "")
        if other_foot_z < -c.ground_penetration_tolerance_m:
            return f"inconsistent: the other foot is {-other_foot_z:.3f} m below the ground" + \
                (cause if fault else " (wrong stance leg?)")
        return ""

    def _invalid(self, t_s: float, cycle: int, st: int, reason: str) -> StateEstimate:
        """The last valid estimate, marked invalid with ``reason`` (zeros before any)."""
        self.invalid_count += 1
        last = self._last
        if last is None:
            z2, z7 = _frozen(np.zeros(2)), _frozen(np.zeros(NQ))
            return StateEstimate(cycle=int(cycle), t_s=float(t_s), stance_leg=st, reference_leg=LEG_LEFT, q=z7, v=z7,
                                 theta=0.0, theta_dot=0.0, sigma=0.0, com=z2, com_velocity=z2, hip=z2, hip_velocity=z2,
                                 swing_foot=z2, swing_foot_velocity=z2, anchor=z2, boom_height_error=0.0, valid=False,
                                 reason=reason, leg_switches=self.leg_switches, invalid_count=self.invalid_count)
        return replace(last, cycle=int(cycle), t_s=float(t_s), stance_leg=st, valid=False, reason=reason,
                       leg_switches=self.leg_switches, invalid_count=self.invalid_count,
                       sensor_fault=self.sensor_check.active)
