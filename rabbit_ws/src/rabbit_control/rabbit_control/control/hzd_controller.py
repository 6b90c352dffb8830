"""The HZD controller core: the estimate and the phase in, four joint torques out
(seed Fig. 15; topics /rabbit/hw/command, rabbit_msgs/MotorCommand, and
/rabbit/hzd/status, rabbit_msgs/HzdStatus).

Walking (SINGLE_LEFT/RIGHT, MODE_WALK) enforces the active gait's virtual constraints
y = h0(q) - hd(theta) (seed eq. 14, 19; rabbit_control.hzd.outputs) with

    y' = h0' - hd'(theta) theta_dot

computed for the stance leg of the *phase* (not the estimate's: on the sample of an
impact the estimate may still be labelled with the old stance leg; only the angles and
their rates are used). Outside s in [0, 1] hd is held at its end value (hd' = hd'' = 0).

- law "pd" (the robot's, seed "Experiments"; IJRR 2004): u = -K_P y - K_D y' per joint,
  K_P 2000 (hip) / 1500 (knee) N m/rad, K_D 10 N m s/rad (the gains used on the robot, Westervelt, Buche, Grizzle IJRR 2004, taken
  to be at the joint, N m per rad of joint angle: with the 0.83 kg m^2 reflected rotor
  inertia plus a link's ~0.5-1 kg m^2 they give about 6 Hz, damping ratio ~0.1 from K_D
  alone, ~0.25 with the joints' own viscous friction), plus the friction feed-forward,
  plus (``pd_feedforward``) the nominal constraint torque u*(theta, theta_dot) of seed
  eq. (13), evaluated on the constraint surface at the current theta, theta_dot.
- law "iol" (seed Appendix): u = (LgLf h)^-1 (v - Lf^2 h) on the pinned model
  (rabbit_control.control.output_dynamics), v = -(K_P/eps^2) y - (K_D/eps) y', plus the
  friction feed-forward (set ``friction_scale`` 0 for a frictionless plant). Default gains
  400 1/s^2, 40 1/s (20 rad/s, critically damped): multiplied by the ~2-5 kg m^2 the
  decoupling matrix puts in front of them they are about the PD law's stiffness with
  several times its damping; with 1600, 80 the quantisation noise of the estimated rates
  (y' noise ~0.1 rad/s rms) drove the hips into the torque limit mid-step in closed loop.
- Speed by torso lean: the offset d is subtracted from both hip targets (the legs'
  world configuration at a given theta is unchanged, the torso leans forward by d, and
  the constraint surface stays impact invariant). A new offset is approached at
  ``torso_offset_rate_rad_s``; its rate is not fed to y'.
- Gait switch (``request_gait``): while walking the new gait becomes active at the next
  impact (the phase's step count changes between two single-support samples), never
  mid-step. Continuity: the outputs are not blended; just after that impact y jumps by
  hd_old(theta+) - hd_new(theta+) (zero when both gaits share the post-impact posture)
  and the feedback removes it within the step.
- STANDING (MODE_STAND): PD (the pd gains) on a posture target -- the gait's hd(s = 0),
  the open stance after an impact, with the front leg as stance -- plus the least-norm
  double-support gravity compensation (rabbit_control.control.standing); no friction
  feed-forward (friction helps to hold a posture).
- Safe command (MODE_SAFE): u = -K_safe qdot (joint damping; a non-finite rate gives 0),
  saturated, when the phase is FALLEN or STOPPED, the estimate is invalid, the newest
  estimate is more than ``max_state_age_cycles`` older than the cycle being answered,
  or any input or the computed command is not finite (counted in ``errors``). The
  output never contains NaN.
- Saturation: every torque is clipped to +/- ``torque_limit_nm`` and flagged.
Efforts are in the URDF actuated order (left_hip, left_knee, right_hip, right_knee);
the status vectors (y, dy, h_desired, h_actual) in stance order (stance hip, stance
knee, swing hip, swing knee), as HzdStatus.msg says.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional, Protocol

import numpy as np

from rabbit_control.commutation.leg_commutation import Phase, stance_of
from rabbit_control.commutation.legs import LEG_NONE, front_leg
from rabbit_control.control.friction import FrictionFeedForward
from rabbit_control.control.output_dynamics import PinnedOutputDynamics, solve
from rabbit_control.control.standing import double_support_gravity_torque
from rabbit_runtime.settings import setting, validate_config
from rabbit_control.errors import InputError
from rabbit_control.hzd.fast import GaitEvaluator, PowerBasisCurves, constraint_surface_state, surface_state
from rabbit_control.hzd.gait import Gait
from rabbit_control.hzd.outputs import VirtualLegGeometry, h0_indices
from rabbit_description.model import KNEE, NQ, RabbitModel
from rabbit_control.vocabulary import MODE_PASSIVE, MODE_SAFE, MODE_STAND, MODE_WALK  # rabbit_msgs/MotorCommand.MODE_*

_WALKING = (Phase.SINGLE_LEFT, Phase.SINGLE_RIGHT)


@dataclass(frozen=True)
class ControllerConfig:
    law: str = setting("pd", "-", "how the outputs are zeroed: joint PD (the robot's) or input-output linearisation",
                       choices=("pd", "iol"))
    pd_kp_hip_nm_rad: float = setting(2000.0, "N m/rad", "PD proportional gain, hips", lo=0.0, hi=1e5)
    pd_kp_knee_nm_rad: float = setting(1500.0, "N m/rad", "PD proportional gain, knees", lo=0.0, hi=1e5)
    pd_kd_hip_nms_rad: float = setting(10.0, "N m s/rad", "PD derivative gain, hips", lo=0.0, hi=1e3)
    pd_kd_knee_nms_rad: float = setting(10.0, "N m s/rad", "PD derivative gain, knees", lo=0.0, hi=1e3)
    pd_feedforward: bool = setting(False, "bool", "pd law: add the nominal constraint torque u*(theta, theta_dot) (seed eq. 13)")
    iol_kp_1_s2: float = setting(400.0, "1/s^2", "iol: y'' = -(kp/eps^2) y - (kd/eps) y' (default: 20 rad/s, critically damped)",
                                 lo=0.0, hi=1e6)
    iol_kd_1_s: float = setting(40.0, "1/s", "iol derivative gain", lo=0.0, hi=1e4)
    iol_epsilon: float = setting(1.0, "1", "iol: time-scale factor of the output dynamics (smaller = faster)", lo=1e-3, hi=10.0)
    friction_scale: float = setting(1.0, "1", "fraction of the parameter file's joint friction fed forward", lo=0.0, hi=2.0)
    friction_regularisation_rad_s: float = setting(0.2, "rad/s", "joint speed scale of the regularised Coulomb term",
                                                   lo=1e-4, hi=10.0)
    torque_limit_nm: Optional[float] = setting(None, "N m", "saturation of every joint torque; unset = the parameter file's",
                                               lo=0.1, hi=1e4, optional=True, kind="float")
    safe_damping_nms_rad: float = setting(20.0, "N m s/rad", "safe command: u = -K_safe qdot", lo=0.0, hi=1e3)
    max_state_age_cycles: int = setting(2, "cycles", "an estimate older than this (vs the cycle answered) is stale",
                                        lo=0, hi=1000, integer=True)
    stand_gravity_compensation: bool = setting(True, "bool", "standing: add the double-support gravity torque")
    standing_posture_rad: Optional[tuple] = setting(None, "rad", "standing target (stance hip, stance knee, swing hip, "
                                                    "swing knee); unset = the gait's hd(s = 0)", lo=-math.pi, hi=math.pi,
                                                    length=4, optional=True)
    front_leg_hysteresis_rad: float = setting(0.02, "rad", "standing: margin for choosing the front leg", lo=0.0, hi=0.5)
    torso_offset_max_rad: float = setting(0.3, "rad", "largest accepted torso lean offset", lo=0.0, hi=1.0)
    torso_offset_rate_rad_s: float = setting(0.5, "rad/s", "rate at which a new lean offset is approached", lo=1e-3, hi=100.0)
    switch_blend_s: float = setting(0.5, "1", "after a gait switch, the output error at the impact is blended out "
                                    "over this much of s (0 = no blend: y jumps)", lo=0.0, hi=1.0)
    passive: bool = setting(False, "bool", "zero torque whenever the command would not be the safe one (MODE_PASSIVE)")

    def __post_init__(self) -> None:
        validate_config(self)


class StateLike(Protocol):
    cycle: int
    q: Any        # (7,)
    v: Any        # (7,)
    valid: bool


class PhaseLike(Protocol):
    phase: int
    step: int


@dataclass(frozen=True)
class ControllerOutput:
    """One cycle's command (MotorCommand) and status (HzdStatus)."""

    cycle: int
    t_s: float
    effort: np.ndarray            # (4,) [N m], URDF order left_hip, left_knee, right_hip, right_knee
    mode: int                     # MODE_*
    gait: str
    stance_leg: int               # the stance leg used (front leg when standing; LEG_NONE when safe)
    theta: float                  # [rad]
    s: float                      # (theta - theta_plus)/(theta_minus - theta_plus), not clamped
    y: np.ndarray                 # (4,) [rad], stance order
    dy: np.ndarray                # (4,) [rad/s]
    h_desired: np.ndarray         # (4,) [rad]
    h_actual: np.ndarray          # (4,) [rad]
    torso_offset: float           # [rad]
    saturated: bool
    saturated_joints: tuple       # (4,) bool, URDF order
    safe_reason: str              # why the safe command ('' otherwise)
    errors: int                   # non-finite inputs or commands since start
    safe_cycles: int              # cycles answered with the safe command since start


def _ro(a: np.ndarray) -> np.ndarray:
    """``a`` (a fresh array this module owns) made read-only, without a copy."""
    a.setflags(write=False)
    return a


_Z4 = _ro(np.zeros(4))
_PHASES = {int(p): p for p in Phase}


# The fast gait evaluators live in rabbit_control.hzd.fast, beside the reference forms they must
# equal; their names stay importable from here.
_surface_state = surface_state
__all__ = ["HzdController", "ControllerConfig", "ControllerOutput", "GaitEvaluator", "PowerBasisCurves",
           "constraint_surface_state", "MODE_SAFE", "MODE_STAND", "MODE_WALK", "MODE_PASSIVE"]
_new = object.__new__
_set = object.__setattr__
_F64 = np.dtype(float)


class HzdController:
    """Virtual-constraint tracking for RABBIT (pd or iol), standing, and the safe command."""

    def __init__(self, rabbit: RabbitModel, gait: Gait, config: Optional[ControllerConfig] = None) -> None:
        self.rabbit = rabbit
        self.config = c = config if config is not None else ControllerConfig()
        self.geometry = VirtualLegGeometry(rabbit.params.femur.length_m, rabbit.params.tibia.length_m)
        self.dynamics = PinnedOutputDynamics(rabbit)
        self.data = rabbit.create_data()
        self.friction = FrictionFeedForward(rabbit.params, scale=c.friction_scale,
                                            regularisation_rad_s=c.friction_regularisation_rad_s)
        self.torque_limit_nm = float(c.torque_limit_nm if c.torque_limit_nm is not None else rabbit.params.torque_limit_nm)
        self._kp = np.array([c.pd_kp_hip_nm_rad, c.pd_kp_knee_nm_rad] * 2)
        self._kd = np.array([c.pd_kd_hip_nms_rad, c.pd_kd_knee_nms_rad] * 2)
        self._urdf_of = tuple(np.array(h0_indices(st)) - 3 for st in (0, 1))   # stance-order row -> effort index
        self._h0 = tuple(np.array(h0_indices(st)) for st in (0, 1))
        self._gait = GaitEvaluator(gait)
        self._pending: Optional[GaitEvaluator] = None
        self.torso_offset = 0.0
        self._offset_command = 0.0
        self._t_last: Optional[float] = None
        self._last_phase: Optional[int] = None
        self._last_step: Optional[int] = None
        self._front: Optional[int] = None
        self.errors = 0
        self.safe_cycles = 0
        self.gait_switches = 0
        self.speculation_hits = 0     # speculated steps confirmed (speculate / step_confirmed)
        self.speculation_misses = 0   # ... undone (a transition, a request in between)
        self._blend_pending = False
        self._blend: Optional[tuple] = None   # (s0, length, e0, de0/ds) of the active switch transition
        # Per-cycle constants as Python values: the laws run on scalars (4 joints), with numpy only for the
        # products whose rounding the commands were built on (dot, matrix-vector, tanh, the dynamics).
        self._kp4, self._kd4 = tuple(self._kp.tolist()), tuple(self._kd.tolist())
        self._rows = tuple(tuple(int(i) for i in h0_indices(st)) for st in (0, 1))     # q index of each output row
        self._cols = tuple(tuple(int(i) - 3 for i in h0_indices(st)) for st in (0, 1))  # effort index of each row
        self._jth = tuple(self.geometry.theta_jacobian(np.zeros(NQ), st) for st in (0, 1))
        self._visc4 = tuple(float(x) for x in self.friction.viscous_nms.tolist())
        self._coul4 = tuple(float(x) for x in self.friction.coulomb_nm.tolist())
        self._reg = self.friction.regularisation_rad_s
        self._law_pd = c.law == "pd"
        self._values: tuple = ((), ())
        # v_cmd = -(kp/eps^2) y - (kd/eps) y' (_iol_values): the two scalar gains
        self._iol_gains = (-(c.iol_kp_1_s2 / c.iol_epsilon**2), (c.iol_kd_1_s / c.iol_epsilon))
        self._posture = None if c.standing_posture_rad is None else np.array(c.standing_posture_rad, dtype=float).tolist()
        self._speculation: Optional[tuple] = None   # see speculate()

    @property
    def gait(self) -> Gait:
        """The active gait."""
        return self._gait.gait

    # ---- commands ------------------------------------------------------------------------
    def request_gait(self, gait: Gait) -> tuple[bool, str]:
        """Switch to ``gait``: at the next impact when walking, at once otherwise."""
        ev = GaitEvaluator(gait)          # converted now, not on the impact's cycle
        self.discard_speculation()        # the request comes before the step not yet confirmed
        if self._last_phase in _WALKING:
            self._pending = ev
            return True, f"gait {gait.name} takes effect at the next impact"
        self._gait = ev
        return True, f"gait {gait.name} active"

    def set_torso_offset(self, offset_rad: float) -> None:
        """Command a torso lean offset d [rad] (+ = lean forward, faster); approached at the rate limit.

        Raises:
            InputError: not finite or beyond ``torso_offset_max_rad``.
        """
        lim = self.config.torso_offset_max_rad
        if not isinstance(offset_rad, (int, float)) or not math.isfinite(offset_rad) or abs(offset_rad) > lim:
            raise InputError(f"torso offset {offset_rad!r} rad: must be finite and within +/-{lim} rad "
                             f"(ControllerConfig.torso_offset_max_rad)")
        self.discard_speculation()
        self._offset_command = float(offset_rad)

    # ---- the per-cycle step ------------------------------------------------------------------
    def step(self, t_s: float, cycle: int, state: StateLike, phase: PhaseLike) -> ControllerOutput:
        """The command answering sensor sample ``cycle`` (time ``t_s`` [s]) from the newest estimate and phase."""
        self._slew_offset(t_s)
        q, v, ph, reason = self._checked_state(cycle, state, phase)
        if ph is not None:
            self._track_impacts(ph, int(phase.step))
        if reason:
            return self._safe(t_s, cycle, v, reason)
        try:
            if ph == Phase.STANDING:
                out = self._stand(t_s, cycle, q, v)
            else:
                out = self._walk(t_s, cycle, q, v, stance_of(ph))
        except np.linalg.LinAlgError as exc:
            self.errors += 1
            return self._safe(t_s, cycle, v, f"singular decoupling or contact matrix ({exc})")
        if not math.isfinite(sum(out[0])):
            self.errors += 1
            return self._safe(t_s, cycle, v, "non-finite command computed")
        return self._finish(t_s, cycle, *out)

    # ---- speculation: the step computed before the cycle's phase is in ------------------------------
    def speculate(self, t_s: float, cycle: int, state: StateLike, phase: PhaseLike) -> None:
        """Compute ``step(t_s, cycle, state, phase)`` now, ``phase`` being a guess of the cycle's phase,
        and keep it for :meth:`step_confirmed`.

        In the node graph the estimate of cycle k arrives before the phase of cycle k, which the
        commutation decides from that very estimate; the phase changes only at transitions (a few
        cycles a step). So the controller can compute while the commutation does, with the phase of
        cycle k - 1 as the guess, and only publish when the real phase confirms it. Everything the step
        carries from cycle to cycle (the torso offset's slew, the impact bookkeeping, the blend, the
        counters) is saved first and restored if the guess was wrong, so the outputs and the
        controller's state are exactly those of one ``step`` with the real phase.
        """
        self.discard_speculation()
        saved = self.__dict__.copy()   # every attribute the step rebinds (it mutates none in place)
        out = self.step(t_s, cycle, state, phase)
        self._speculation = (saved, t_s, cycle, state, phase.phase, phase.step, out)

    def step_confirmed(self, t_s: float, cycle: int, state: StateLike, phase: PhaseLike) -> ControllerOutput:
        """``step(t_s, cycle, state, phase)``: the speculated output when it was computed from this very
        time, cycle and state object and a phase equal on what the step reads of it (``phase`` and
        ``step``, same types and values); otherwise the speculation is undone and the step computed."""
        sp = self._speculation
        if sp is not None:
            _, t0, c0, s0, p0, k0, out = sp
            p1, k1 = phase.phase, phase.step
            if s0 is state and c0 == cycle and t0 == t_s and type(p0) is type(p1) and p0 == p1 \
                    and type(k0) is type(k1) and k0 == k1:
                self._speculation = None
                self.speculation_hits += 1
                return out
            self.discard_speculation()
        return self.step(t_s, cycle, state, phase)

    def discard_speculation(self) -> None:
        """Undo a speculated step not yet confirmed (the controller's state as before it); none: nothing."""
        sp = self._speculation
        if sp is not None:
            d = self.__dict__
            hits, misses = self.speculation_hits, self.speculation_misses + 1
            d.clear()
            d.update(sp[0])   # its _speculation is None
            self.speculation_hits, self.speculation_misses = hits, misses

    # ---- checks and bookkeeping ---------------------------------------------------------------
    def _checked_state(self, cycle: int, state: StateLike, phase: PhaseLike):
        """(q, v, phase, reason for the safe command or '')."""
        q, v = state.q, state.v
        if type(q) is not np.ndarray or q.dtype != _F64:
            q = np.asarray(q, dtype=float)
        if type(v) is not np.ndarray or v.dtype != _F64:
            v = np.asarray(v, dtype=float)
        if q.shape != (NQ,) or v.shape != (NQ,):
            self.errors += 1
            return None, np.zeros(NQ), None, f"malformed state: q {q.shape}, v {v.shape} (expected 7 each)"
        p = phase.phase
        ph = _PHASES.get(p) if type(p) is int or isinstance(p, (int, np.integer)) else None
        if ph is None:
            self.errors += 1
            return q, v, None, f"unknown phase {phase.phase!r}"
        if ph is Phase.FALLEN or ph is Phase.STOPPED:
            return q, v, ph, f"phase {ph.name}"
        ql, vl = self._values = q.tolist(), v.tolist()    # the laws' floats (read by _walk and _stand)
        if not math.isfinite(sum(ql) + sum(vl)):   # = q.sum() + v.sum() (sequential, n < 8)
            self.errors += 1
            return q, v, ph, "non-finite state"
        if not state.valid:
            return q, v, ph, "state invalid"
        age = int(cycle) - int(state.cycle)
        if age > self.config.max_state_age_cycles or age < 0:
            return q, v, ph, f"stale state: estimate of cycle {state.cycle} answering cycle {cycle}"
        return q, v, ph, ""

    def _track_impacts(self, ph: Phase, step: int) -> None:
        impact = ph in _WALKING and self._last_phase in _WALKING and step != self._last_step
        if impact and self._pending is not None:
            self._gait, self._pending = self._pending, None
            self.gait_switches += 1
            self._blend_pending = self.config.switch_blend_s > 0.0
        if impact:
            self._blend = None   # a transition lasts at most the step it starts in
        if ph not in _WALKING and self._pending is not None:   # walking ended: nothing to wait for
            self._gait, self._pending = self._pending, None
        self._last_phase, self._last_step = ph, step

    def _slew_offset(self, t_s: float) -> None:
        dt = 0.0 if self._t_last is None else max(t_s - self._t_last, 0.0)
        self._t_last = t_s
        step = self.config.torso_offset_rate_rad_s * dt
        self.torso_offset += min(max(self._offset_command - self.torso_offset, -step), step)

    # ---- laws -------------------------------------------------------------------------------
    def _theta_jacobian(self, q, st: int) -> np.ndarray:
        """VirtualLegGeometry.theta_jacobian(q, st) (the same expression), in a buffer of this object."""
        J = self._jth[st]
        k = q[KNEE[st]]
        g = self.geometry
        lf, lt = g.lf, g.lt
        r2 = lf * lf + lt * lt + 2 * lf * lt * math.cos(k)
        J[KNEE[st]] = (lt * lt + lf * lt * math.cos(k)) / r2
        return J

    def _friction(self, v: np.ndarray, vl: list) -> list:
        """FrictionFeedForward.torque(v[3:]) (the same operations; numpy's tanh, as there)."""
        th = np.tanh(v[3:] / self._reg).tolist()
        f, c = self._visc4, self._coul4
        return [f[0] * vl[3] + c[0] * th[0], f[1] * vl[4] + c[1] * th[1], f[2] * vl[5] + c[2] * th[2],
                f[3] * vl[6] + c[3] * th[3]]

    def _walk(self, t_s: float, cycle: int, q: np.ndarray, v: np.ndarray, st: int):
        ql, vl = self._values      # q.tolist(), v.tolist() of this cycle (_checked_state)
        theta = self.geometry.theta(ql, st)
        theta_dot = float(self._theta_jacobian(ql, st).dot(v))   # .dot: the same BLAS call as @, cheaper
        hd, dhd, ddhd, s = self._gait.desired_values(theta, self.torso_offset)
        r0, r1, r2, r3 = self._rows[st]
        h = [ql[r0], ql[r1], ql[r2], ql[r3]]
        hdot = [vl[r0], vl[r1], vl[r2], vl[r3]]
        if self._blend_pending:
            self._start_blend(np.array(h), np.array(hdot), np.array(hd), np.array(dhd), s, theta_dot)
        if self._blend is not None:
            hd, dhd, ddhd = (x.tolist() for x in self._blended(np.array(hd), np.array(dhd), np.array(ddhd), s))
        y = [h[0] - hd[0], h[1] - hd[1], h[2] - hd[2], h[3] - hd[3]]
        dy = [hdot[0] - dhd[0] * theta_dot, hdot[1] - dhd[1] * theta_dot, hdot[2] - dhd[2] * theta_dot,
              hdot[3] - dhd[3] * theta_dot]
        u = [0.0, 0.0, 0.0, 0.0]
        if self._law_pd:
            kp, kd = self._kp4, self._kd4
            c0, c1, c2, c3 = self._cols[st]
            u[c0] = -kp[0] * y[0] - kd[0] * dy[0]
            u[c1] = -kp[1] * y[1] - kd[1] * dy[1]
            u[c2] = -kp[2] * y[2] - kd[2] * dy[2]
            u[c3] = -kp[3] * y[3] - kd[3] * dy[3]
            if self.config.pd_feedforward:
                n = self._nominal_values(st, theta, theta_dot, hd, dhd, ddhd)
                u = [u[0] + n[0], u[1] + n[1], u[2] + n[2], u[3] + n[3]]
        else:
            n = self._iol_values(q, v, st, y, dy, dhd, ddhd)
            u = [0.0 + n[0], 0.0 + n[1], 0.0 + n[2], 0.0 + n[3]]
        f = self._friction(v, vl)
        u = [u[0] + f[0], u[1] + f[1], u[2] + f[2], u[3] + f[3]]
        return u, MODE_WALK, st, theta, s, y, dy, hd, h

    # ---- gait-switch transition ---------------------------------------------------------------
    # After a switch the post-impact state is on the old gait's surface, not the new one's: y
    # jumps by hd_old(theta+) - hd_new(theta+). Instead of letting the feedback absorb the jump,
    # the new constraints are corrected by a cubic term c(s) that starts at the measured error
    # with zero slope in s and vanishes, with zero slope, at s0 + switch_blend_s: y = 0 at the
    # switch, and the new gait's own constraints from mid-step on (in the spirit of the transition
    # constraints of Westervelt et al., "Feedback Control of Dynamic Bipedal Robot Locomotion", 6.6).
    def _start_blend(self, h, hdot, hd, dhd, s, theta_dot) -> None:
        self._blend_pending = False
        e0 = h - hd
        # Only the position error is blended: the rate estimate just after an impact straddles it
        # (the driver's fit window), so the slope starts at zero and the feedback takes the rest.
        de0 = np.zeros(4)
        self._blend = (float(s), float(self.config.switch_blend_s), e0.copy(), de0)

    def _blended(self, hd, dhd, ddhd, s):
        s0, length, e0, de0 = self._blend
        tau = (s - s0) / length
        if tau >= 1.0:
            self._blend = None
            return hd, dhd, ddhd
        tau = max(tau, 0.0)
        span = self._gait.span
        c = e0 * (1 - 3 * tau**2 + 2 * tau**3) + de0 * length * (tau - 2 * tau**2 + tau**3)
        dc = e0 * (-6 * tau + 6 * tau**2) / length + de0 * (1 - 4 * tau + 3 * tau**2)
        ddc = e0 * (-6 + 12 * tau) / length**2 + de0 * (-4 + 6 * tau) / length
        return hd + c, dhd + dc / span, ddhd + ddc / (span * span)

    def _stand(self, t_s: float, cycle: int, q: np.ndarray, v: np.ndarray):
        ql, vl = self._values      # q.tolist(), v.tolist() of this cycle (_checked_state)
        st = self._front = front_leg(self.geometry, ql, self._front, self.config.front_leg_hysteresis_rad)
        target = self._posture if self._posture is not None else self._gait.posture()
        r0, r1, r2, r3 = self._rows[st]
        h = [ql[r0], ql[r1], ql[r2], ql[r3]]
        hdot = [vl[r0], vl[r1], vl[r2], vl[r3]]
        y = [h[0] - target[0], h[1] - target[1], h[2] - target[2], h[3] - target[3]]
        kp, kd = self._kp4, self._kd4
        u = [0.0, 0.0, 0.0, 0.0]
        c0, c1, c2, c3 = self._cols[st]
        u[c0] = -kp[0] * y[0] - kd[0] * hdot[0]
        u[c1] = -kp[1] * y[1] - kd[1] * hdot[1]
        u[c2] = -kp[2] * y[2] - kd[2] * hdot[2]
        u[c3] = -kp[3] * y[3] - kd[3] * hdot[3]
        if self.config.stand_gravity_compensation:
            g = double_support_gravity_torque(self.rabbit, self.data, q).tolist()
            u = [u[0] + g[0], u[1] + g[1], u[2] + g[2], u[3] + g[3]]
        theta = self.geometry.theta(ql, st)
        return u, MODE_STAND, st, theta, self._gait.s_of_theta(theta), y, hdot, list(target), h

    def _iol_values(self, q: np.ndarray, v: np.ndarray, st: int, y: list, dy: list, dhd: list, ddhd: list) -> list:
        """u = (LgLf h)^-1 (v_cmd - Lf^2 h) (seed Appendix) [N m], URDF order, without friction;
        v_cmd = -(kp/eps^2) y - (kd/eps) y', on floats."""
        LgLf, Lf2, _, _ = self.dynamics._terms(q, v, st, np.array(dhd), dhd, ddhd)
        k1, k2 = self._iol_gains
        return solve(LgLf, np.array([k1 * y[i] - k2 * dy[i] - Lf2[i] for i in range(4)])).tolist()

    def _nominal_values(self, st: int, theta: float, theta_dot: float, hd: list, dhd: list, ddhd: list) -> list:
        """:meth:`_nominal` on floats (the same operations)."""
        qz, vz = surface_state(self.geometry, hd, dhd, st, theta, theta_dot)
        LgLf, Lf2, _, _ = self.dynamics._terms(qz, vz, st, np.array(dhd), dhd, ddhd)
        return solve(LgLf, np.array([-x for x in Lf2])).tolist()

    def nominal_torque(self, q: np.ndarray, st: int, theta: float, theta_dot: float) -> np.ndarray:
        """u*(theta, theta_dot) (seed eq. 13): the torque that keeps y = 0 at the point of the
        constraint surface with this theta, theta_dot (and this torso offset) [N m], URDF order."""
        hd, dhd, ddhd, _ = self._gait.desired(theta, self.torso_offset)
        return self._nominal(st, theta, theta_dot, hd, dhd, ddhd)

    def _nominal(self, st: int, theta: float, theta_dot: float, hd: np.ndarray, dhd: np.ndarray,
                 ddhd: np.ndarray) -> np.ndarray:
        qz, vz = _surface_state(self.geometry, hd, dhd, st, theta, theta_dot)
        LgLf, Lf2, _, _ = self.dynamics.terms(qz, vz, st, dhd, ddhd)
        return solve(LgLf, -Lf2)

    # ---- outputs -------------------------------------------------------------------------------
    def _finish(self, t_s: float, cycle: int, u: list, mode: int, st: int, theta: float, s: float,
                y: list, dy: list, hd: list, h: list) -> ControllerOutput:
        if self.config.passive:
            u, mode = [0.0, 0.0, 0.0, 0.0], MODE_PASSIVE
        lim = self.torque_limit_nm
        nl = -lim
        u0, u1, u2, u3 = u
        sat = (abs(u0) > lim, abs(u1) > lim, abs(u2) > lim, abs(u3) > lim)
        # np.minimum(np.maximum(u, -lim), lim) on the four (finite) floats: maximum keeps u when u >= -lim
        # (so -0.0 stays -0.0), minimum keeps it when <= lim
        u0 = u0 if u0 >= nl else nl
        u1 = u1 if u1 >= nl else nl
        u2 = u2 if u2 >= nl else nl
        u3 = u3 if u3 >= nl else nl
        blk = np.array((u0 if u0 <= lim else lim, u1 if u1 <= lim else lim, u2 if u2 <= lim else lim,
                        u3 if u3 <= lim else lim, *y, *dy, *hd, *h))
        blk.setflags(write=False)
        out = _new(ControllerOutput)
        _set(out, "__dict__", {
            "cycle": int(cycle), "t_s": float(t_s), "effort": blk[0:4], "mode": mode, "gait": self._gait.name,
            "stance_leg": st, "theta": float(theta), "s": float(s), "y": blk[4:8], "dy": blk[8:12],
            "h_desired": blk[12:16], "h_actual": blk[16:20], "torso_offset": self.torso_offset,
            "saturated": sat[0] or sat[1] or sat[2] or sat[3], "saturated_joints": sat, "safe_reason": "",
            "errors": self.errors, "safe_cycles": self.safe_cycles})
        return out

    def _saturate(self, u: np.ndarray) -> tuple[np.ndarray, tuple]:
        """(u clipped to +/- the torque limit, read-only; per-joint saturation flags)."""
        lim = self.torque_limit_nm
        return _ro(np.minimum(np.maximum(u, -lim), lim)), tuple(abs(x) > lim for x in u.tolist())

    def _safe(self, t_s: float, cycle: int, v: np.ndarray, reason: str) -> ControllerOutput:
        self.safe_cycles += 1
        rates = np.asarray(v, dtype=float)[3:] if np.shape(v) == (NQ,) else np.zeros(4)
        rates = np.where(np.isfinite(rates), rates, 0.0)
        effort, sat = self._saturate(-self.config.safe_damping_nms_rad * rates)
        out = _new(ControllerOutput)
        _set(out, "__dict__", {
            "cycle": int(cycle), "t_s": float(t_s), "effort": effort, "mode": MODE_SAFE, "gait": self._gait.name,
            "stance_leg": LEG_NONE, "theta": 0.0, "s": 0.0, "y": _Z4, "dy": _Z4, "h_desired": _Z4, "h_actual": _Z4,
            "torso_offset": self.torso_offset, "saturated": any(sat), "saturated_joints": sat, "safe_reason": reason,
            "errors": self.errors, "safe_cycles": self.safe_cycles})
        return out
