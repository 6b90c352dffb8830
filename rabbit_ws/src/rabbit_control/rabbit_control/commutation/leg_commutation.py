"""Leg commutation: the state machine that decides which leg is the stance leg (seed Fig.
15, "contact switches ... for detecting impacts and determining the support leg";
topic /rabbit/phase, rabbit_msgs/GaitPhase).

Phases and transitions (every transition carries a reason string)::

    STANDING --walk requested, state valid--> SINGLE_<front leg>
    SINGLE_L <--touchdown of the swing leg (guarded)--> SINGLE_R      step += 1
    STANDING, SINGLE_* --fall detected--> FALLEN
    any --stop requested--> STOPPED            FALLEN, STOPPED --reset()--> STANDING

- Walk start: the front leg (foot ahead of the hip, :func:`legs.front_leg`) is the first
  stance leg, so the rear leg lifts first: the open stance before the push is the
  configuration just after an impact (theta near theta_plus < 0).
- Touchdown guard (the reset of the hybrid model, seed eq. 5, happens on the robot at
  this event): the swing leg's *debounced* switch is closed, it has been open at least
  once since the phase began (a foot that never lifted cannot touch down), the phase has
  lasted ``min_time_in_phase_s``, and
    forward:  theta >= theta_plus + guard_s_forward (theta_minus - theta_plus) and
              theta_dot > -direction_rate_rad_s;
    backward: theta <= theta_plus + guard_s_backward (theta_minus - theta_plus) and
              theta_dot < -direction_rate_rad_s.
  Walking backward (seed: pushed back, theta decreases and the constraints still hold,
  so the swing leg is carried back and lands behind, near theta_plus): the backward
  guard relabels the legs as a forward impact does; the new stance leg then starts near
  s = 1 with theta decreasing. The rate condition keeps a scuff of the swing foot just
  after lift-off (small s, theta increasing) from being taken for a backward step.
  Touches that fail the guard are counted (``rejected_touchdowns``), not acted on; a
  swing foot that lands early and stays down is accepted on the first sample the guard
  holds.
- FALLEN: hip below ``hip_min_height_m``, |torso pitch| above ``torso_max_pitch_rad``,
  a knee below ``knee_min_height_m``, or (single support) the stance switch open for
  ``liftoff_timeout_s``: an unexpected lift-off.
- An invalid state (estimator ``valid`` false) makes no transition and detects no fall;
  it is counted. A gait switch requested while walking takes effect at the next touchdown
  (the controller switches at the same impact, on the step count).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any, Optional, Protocol, Sequence

import numpy as np

from rabbit_control.commutation.legs import LEG_LEFT, LEG_NONE, LEG_RIGHT, front_leg
from rabbit_runtime.settings import setting, validate_config
from rabbit_control.errors import GaitError, InputError
from rabbit_control.vocabulary import Phase
from rabbit_control.hzd.outputs import VirtualLegGeometry
from rabbit_description.model import HIP, IPITCH, IZ, KNEE
from rabbit_description.parameters import RabbitParameters


def stance_of(phase: int) -> int:
    """The stance leg of a phase (LEG_NONE outside single support)."""
    return LEG_LEFT if phase == Phase.SINGLE_LEFT else LEG_RIGHT if phase == Phase.SINGLE_RIGHT else LEG_NONE


def single_phase(leg: int) -> Phase:
    return Phase.SINGLE_LEFT if leg == LEG_LEFT else Phase.SINGLE_RIGHT


_LEG_NAME = ("left", "right")
_STANCE = {Phase.SINGLE_LEFT: LEG_LEFT, Phase.SINGLE_RIGHT: LEG_RIGHT}
_F64 = np.dtype(float)
_new = object.__new__
_set = object.__setattr__


def _finite(values: list, arr: np.ndarray) -> bool:
    """np.all(np.isfinite(arr)), decided by the sum of the values when it is finite (then every value is)."""
    return math.isfinite(sum(values)) or bool(np.all(np.isfinite(arr)))


class GaitRange(Protocol):
    theta_plus: float
    theta_minus: float
    name: str


class StateLike(Protocol):
    """What the commutation reads of an estimate (StateEstimate or a HybridState message)."""

    q: Any        # (7,)
    v: Any        # (7,)
    valid: bool


@dataclass(frozen=True)
class CommutationConfig:
    guard_s_forward: float = setting(0.8, "1", "forward touchdown accepted at s >= this", lo=0.0, hi=1.0)
    guard_s_backward: float = setting(0.2, "1", "backward touchdown accepted at s <= this", lo=0.0, hi=1.0)
    direction_rate_rad_s: float = setting(0.05, "rad/s", "theta_dot below -this is walking backward", lo=0.0, hi=5.0)
    min_time_in_phase_s: float = setting(0.15, "s", "no touchdown accepted earlier in a step", lo=0.0, hi=5.0)
    liftoff_timeout_s: float = setting(0.05, "s", "stance switch open this long in single support is a fall", lo=0.0, hi=5.0)
    hip_min_height_m: float = setting(0.5, "m", "hip below this is a fall", lo=0.0, hi=1.0)
    torso_max_pitch_rad: float = setting(0.7, "rad", "|torso pitch| above this is a fall", lo=0.05, hi=math.pi)
    knee_min_height_m: float = setting(0.2, "m", "a knee below this is a fall (kneeling, collapsing)", lo=0.0, hi=0.8)
    front_leg_hysteresis_rad: float = setting(0.02, "rad", "walk start: margin for choosing the front leg", lo=0.0, hi=0.5)

    def __post_init__(self) -> None:
        validate_config(self)


@dataclass(frozen=True)
class PhaseOutput:
    """One sample's decision; the fields of rabbit_msgs/GaitPhase (plus diagnostics)."""

    cycle: int
    t_s: float
    phase: Phase
    previous_phase: Phase
    transition: bool              # the phase changed on this sample
    step: int                     # touchdowns (forward and backward) since walking began
    time_in_phase: float          # [s]
    theta_at_transition: float    # old stance leg's theta at the last touchdown [rad]
    sigma_at_transition: float    # angular momentum about the old stance foot then [kg m^2/s] (NaN if not given)
    reason: str                   # why the last transition happened
    stance_leg: int               # 0, 1 or LEG_NONE
    backward_steps: int           # of ``step``, those taken walking backward
    rejected_touchdowns: int      # swing-switch closings that failed the guard
    invalid_states: int           # samples with an invalid state (no decision taken)
    gait: str                     # gait whose theta range the guard uses


class LegCommutation:
    """The stance-leg state machine of RABBIT's walking controller."""

    def __init__(self, params: RabbitParameters, gait: GaitRange, config: Optional[CommutationConfig] = None) -> None:
        self.params = params
        self.config = config if config is not None else CommutationConfig()
        self.geometry = VirtualLegGeometry(params.femur.length_m, params.tibia.length_m)
        self._gait = self._checked_gait(gait)
        self.history: deque = deque(maxlen=200)   # (cycle, from, to, reason) of recent transitions
        self._lf, self._lt = self.geometry.lf, self.geometry.lt
        self._jth = tuple(self.geometry.theta_jacobian(np.zeros(7), st) for st in (LEG_LEFT, LEG_RIGHT))
        self._gait_name = (None, "")
        self.reset()

    # ---- commands ---------------------------------------------------------------------
    def reset(self) -> None:
        """Back to STANDING, counters cleared."""
        self.phase = Phase.STANDING
        self.previous_phase = Phase.STANDING
        self.reason = "start"
        self.step_count = 0
        self.backward_steps = 0
        self.rejected_touchdowns = 0
        self.invalid_states = 0
        self.theta_at_transition = 0.0
        self.sigma_at_transition = math.nan
        self._t_phase: Optional[float] = None
        self._armed = False
        self._swing_was_closed = False
        self._liftoff_since: Optional[float] = None
        self._walk_requested = False
        self._stop_requested = False
        self._pending_gait: Optional[GaitRange] = None

    def request_walk(self) -> tuple[bool, str]:
        """Ask to start walking at the next valid sample (only from STANDING)."""
        if self.phase != Phase.STANDING:
            return False, f"cannot start walking from {self.phase.name}; reset() to STANDING first"
        self._walk_requested = True
        return True, "walking starts at the next valid sample"

    def request_stop(self) -> tuple[bool, str]:
        """Ask for STOPPED at the next sample."""
        if self.phase in (Phase.FALLEN, Phase.STOPPED):
            return False, f"already {self.phase.name}"
        self._stop_requested = True
        return True, "stopping at the next sample"

    def request_gait(self, gait: GaitRange) -> tuple[bool, str]:
        """Use ``gait``'s theta range: at the next touchdown when walking, at once otherwise."""
        g = self._checked_gait(gait)
        if self.phase in (Phase.SINGLE_LEFT, Phase.SINGLE_RIGHT):
            self._pending_gait = g
            return True, f"gait {g.name} takes effect at the next touchdown"
        self._gait = g
        return True, f"gait {g.name} active"

    @property
    def gait(self) -> GaitRange:
        return self._gait

    # ---- the per-cycle step -------------------------------------------------------------
    def step(self, t_s: float, cycle: int, state: StateLike, contact: Sequence[bool]) -> PhaseOutput:
        """Decide the phase of sample ``cycle`` at ``t_s`` [s] from the estimate and the debounced contacts."""
        if len(contact) != 2:
            raise InputError(f"leg commutation (cycle {cycle}): contact must be (left, right), got {contact!r}")
        if self._t_phase is None:
            self._t_phase = t_s
        transition = False
        if self._stop_requested:
            self._stop_requested = False
            if self.phase not in (Phase.FALLEN, Phase.STOPPED):
                transition = self._enter(Phase.STOPPED, t_s, cycle, "stop commanded")
        if self.phase in (Phase.STANDING, Phase.SINGLE_LEFT, Phase.SINGLE_RIGHT) and not transition:
            q, v = state.q, state.v
            if type(q) is not np.ndarray or q.dtype != _F64:
                q = np.asarray(q, dtype=float)
            if type(v) is not np.ndarray or v.dtype != _F64:
                v = np.asarray(v, dtype=float)
            ql = q.tolist()
            if not state.valid or not (_finite(ql, q) and _finite(v.tolist(), v)):
                self.invalid_states += 1
            else:
                transition = self._decide(t_s, cycle, ql, v, state, (bool(contact[0]), bool(contact[1])))
        return self._output(t_s, cycle, transition)

    # ---- decisions ------------------------------------------------------------------------
    def _decide(self, t_s: float, cycle: int, q: np.ndarray, v: np.ndarray, state: Any,
                contact: tuple[bool, bool]) -> bool:
        fall = self._fall_reason(q)
        if fall:
            return self._enter(Phase.FALLEN, t_s, cycle, fall)
        if self.phase == Phase.STANDING:
            if not self._walk_requested:
                return False
            self._walk_requested = False
            leg = front_leg(self.geometry, q, None, self.config.front_leg_hysteresis_rad)
            self.step_count = self.backward_steps = 0
            return self._enter(single_phase(leg), t_s, cycle,
                               f"walking enabled: front leg {_LEG_NAME[leg]} is the first stance leg "
                               f"(theta {self.geometry.theta(q, leg):+.3f} rad)")
        st = stance_of(self.phase)
        lift = self._liftoff_reason(t_s, contact[st], st)
        if lift:
            return self._enter(Phase.FALLEN, t_s, cycle, lift)
        return self._touchdown(t_s, cycle, q, v, state, contact[1 - st], st)

    def _touchdown(self, t_s: float, cycle: int, q: np.ndarray, v: np.ndarray, state: Any,
                   swing_closed: bool, st: int) -> bool:
        closing = swing_closed and not self._swing_was_closed
        self._swing_was_closed = swing_closed
        if not swing_closed:
            self._armed = True
            return False
        if not self._armed:
            return False
        c, g = self.config, self._gait
        theta = self.geometry.theta(q, st)
        theta_dot = float(self._theta_jacobian(q, st).dot(v))   # .dot: the same BLAS call as @, cheaper
        span = g.theta_minus - g.theta_plus
        s = (theta - g.theta_plus) / span
        long_enough = t_s - self._t_phase >= c.min_time_in_phase_s
        forward = long_enough and s >= c.guard_s_forward and theta_dot > -c.direction_rate_rad_s
        backward = long_enough and s <= c.guard_s_backward and theta_dot < -c.direction_rate_rad_s
        if not (forward or backward):
            self.rejected_touchdowns += closing
            return False
        sw = 1 - st
        self.theta_at_transition = theta
        self.sigma_at_transition = float(getattr(state, "sigma", math.nan))
        self.step_count += 1
        self.backward_steps += backward
        if self._pending_gait is not None:
            self._gait, self._pending_gait = self._pending_gait, None
        return self._enter(single_phase(sw), t_s, cycle,
                           f"touchdown {_LEG_NAME[sw]} ({'forward' if forward else 'backward'}), "
                           f"theta {theta:+.3f} rad, s {s:.2f}")

    def _theta_jacobian(self, q, st: int) -> np.ndarray:
        """VirtualLegGeometry.theta_jacobian(q, st) (the same expression), in a buffer of this object."""
        J = self._jth[st]
        k = q[KNEE[st]]
        lf, lt = self._lf, self._lt
        r2 = lf * lf + lt * lt + 2 * lf * lt * math.cos(k)
        J[KNEE[st]] = (lt * lt + lf * lt * math.cos(k)) / r2
        return J

    def _fall_reason(self, q) -> str:
        c = self.config
        hip_z = q[IZ]
        if hip_z < c.hip_min_height_m:
            return f"fall: hip at {hip_z:.3f} m, below {c.hip_min_height_m} m"
        if abs(q[IPITCH]) > c.torso_max_pitch_rad:
            return f"fall: torso pitched {q[IPITCH]:+.3f} rad, beyond {c.torso_max_pitch_rad} rad"
        lf = self.params.femur.length_m
        for leg in (LEG_LEFT, LEG_RIGHT):
            knee_z = hip_z - lf * math.cos(q[IPITCH] + q[HIP[leg]])
            if knee_z < c.knee_min_height_m:
                return f"fall: {_LEG_NAME[leg]} knee at {knee_z:.3f} m, below {c.knee_min_height_m} m"
        return ""

    def _liftoff_reason(self, t_s: float, stance_closed: bool, st: int) -> str:
        if stance_closed:
            self._liftoff_since = None
            return ""
        if self._liftoff_since is None:
            self._liftoff_since = t_s
        open_s = t_s - self._liftoff_since
        if open_s >= self.config.liftoff_timeout_s:
            return f"fall: unexpected lift-off, stance leg {_LEG_NAME[st]} switch open for {open_s:.3f} s"
        return ""

    # ---- bookkeeping ----------------------------------------------------------------------
    def _enter(self, phase: Phase, t_s: float, cycle: int, reason: str) -> bool:
        self.history.append((int(cycle), self.phase.name, phase.name, reason))
        self.previous_phase, self.phase = self.phase, phase
        self.reason = reason
        self._t_phase = t_s
        self._armed = False
        self._swing_was_closed = True
        self._liftoff_since = None
        return True

    def _checked_gait(self, gait: GaitRange) -> GaitRange:
        tp, tm = float(gait.theta_plus), float(gait.theta_minus)
        if not (math.isfinite(tp) and math.isfinite(tm)) or tm - tp < 1e-3:
            raise GaitError(f"gait {getattr(gait, 'name', '?')}: leg commutation needs theta_minus ({tm}) > "
                            f"theta_plus ({tp}) (a forward gait)")
        return gait

    def _output(self, t_s: float, cycle: int, transition: bool) -> PhaseOutput:
        g = self._gait
        if self._gait_name[0] is not g:
            self._gait_name = (g, str(getattr(g, "name", "")))
        phase = self.phase
        out = _new(PhaseOutput)
        _set(out, "__dict__", {
            "cycle": int(cycle), "t_s": float(t_s), "phase": phase, "previous_phase": self.previous_phase,
            "transition": transition, "step": self.step_count, "time_in_phase": float(t_s - self._t_phase),
            "theta_at_transition": self.theta_at_transition, "sigma_at_transition": self.sigma_at_transition,
            "reason": self.reason, "stance_leg": _STANCE.get(phase, LEG_NONE), "backward_steps": self.backward_steps,
            "rejected_touchdowns": self.rejected_touchdowns, "invalid_states": self.invalid_states,
            "gait": self._gait_name[1]})
        return out
