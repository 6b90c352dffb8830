"""RABBIT's hybrid plant: seven-DOF dynamics, rigid or compliant ground, impacts, events.

One :class:`HybridPlant` integrates one robot -- its own :class:`RabbitModel` built
from the ``RabbitParameters`` it is given, which may differ from the controller's
(DESIGN section 8). ``step(effort, t_end)`` holds the motor torques constant up to
``t_end`` (zero-order hold over a control period) and integrates with fixed-step RK4.

Rigid ground: in each contact mode the constrained dynamics (seed eq. 3) give the
accelerations and the ground forces. Guards are checked at the end of every RK4 step:
a free foot's height (touchdown), a grounded foot's normal force (lift-off), the
friction-cone margin mu F_N - |F_T| of a sticking foot (slip), the x velocity of a
sliding foot (it stops: stick). A guard that turns negative is located inside the step
by the Illinois method on re-integrated partial steps, so a touchdown is found to
``event_time_tolerance_s`` and no foot ever goes below the ground. At a touchdown the
rigid impact (seed eq. 5) with Coulomb friction, a velocity-level complementarity
problem, decides the velocity after it and the new contact set (:mod:`.impact`). After
any contact change, and at the start of every period (the torque has changed), the
contact set must solve the acceleration-level complementarity problem
(:mod:`.complementarity`: each grounded foot sticks inside the cone, slides with its
friction on the cone's edge, or leaves -- including slip onset in either direction
from rest); where the set in force fails it is changed, with events, by the rule
documented there, and where no set is consistent (Painleve) the sliding feet are
stopped by a tangential impact ("tangential_impact" event). Drift of the contact
points off the ground is projected out at the end of each period.

Compliant ground: no constraints; the feet feel the Hunt-Crossley/Coulomb forces of
:class:`.contact.CompliantGround`; touchdown, lift-off and slip are reported at the
RK4 step where they show.

Falls (hip, torso tip or a knee below its threshold) are events; by default the plant
then stops integrating and holds the state still.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rabbit_description.linalg import solve
from rabbit_description.model import IPITCH, IZ, NV, RabbitModel
from rabbit_description.parameters import RabbitParameters
from rabbit_sim_bridge.plant import complementarity as lcp
from rabbit_sim_bridge.plant import events as ev
from rabbit_sim_bridge.plant.actuators import JointFriction
from rabbit_sim_bridge.plant.config import PlantConfig
from rabbit_sim_bridge.plant.contact import LEG_NAMES, CompliantGround, ContactMode, FootMode
from rabbit_sim_bridge.plant.dynamics import PlantDynamics, StateTerms
from rabbit_sim_bridge.plant.errors import InitialStateError, PlantError
from rabbit_sim_bridge.plant.events import PlantEvent
from rabbit_sim_bridge.plant.impact import resolve_impact
from rabbit_sim_bridge.plant.integrator import locate_crossing, rk4_step, rk4_step_values

_CONTACT_TOLERANCE_M = 1e-4      # an initial grounded foot may be this far off z = 0 (then projected) ...
_CONTACT_SPEED_TOLERANCE_MPS = 1e-3  # ... and moving this fast (its velocity is then projected out)
_SIMULTANEOUS_TOUCHDOWN_M = 1e-9  # a second free foot this close to the ground strikes with the first


class _Trial:
    """The end of a (partial) RK4 step: the state's terms, its acceleration and ground forces."""

    __slots__ = ("h", "terms", "accel", "forces", "push_on")

    def __init__(self, h: float, terms: StateTerms, accel: np.ndarray, forces: np.ndarray, push_on: bool) -> None:
        self.h = h
        self.terms = terms
        self.accel = accel
        self.forces = forces
        self.push_on = push_on    # the push term the acceleration was computed with


@dataclass
class _Push:
    force_n: np.ndarray = field(default_factory=lambda: np.zeros(2))  # (x, z) at the hip [N]
    start_s: float = 0.0
    end_s: float = 0.0

    def active(self, t_s: float) -> bool:
        return self.start_s <= t_s < self.end_s


class HybridPlant:
    """RABBIT's seven-DOF hybrid dynamics with a chosen ground model."""

    def __init__(self, params: RabbitParameters, config: PlantConfig | None = None) -> None:
        self.params = params
        self.config = config if config is not None else PlantConfig()
        self.rabbit = RabbitModel(params)
        self.friction_coefficient = (self.config.friction_coefficient if self.config.friction_coefficient
                                     is not None else params.friction_coefficient)
        self.torque_limit_nm = (self.config.torque_limit_nm if self.config.torque_limit_nm is not None
                                else params.torque_limit_nm)
        self.dynamics = PlantDynamics(self.rabbit, friction_coefficient=self.friction_coefficient)
        self.joint_friction = JointFriction(params, enabled=self.config.joint_friction,
                                            smoothing_radps=self.config.friction_smoothing_radps)
        c = self.config
        self.ground = (CompliantGround(c.compliant_stiffness_n_per_m_n, c.compliant_exponent,
                                       c.compliant_damping_s_per_m, self.friction_coefficient,
                                       c.compliant_slip_velocity_mps) if c.ground == "compliant" else None)
        self._kin = self.rabbit.create_data()  # for queries that must not disturb the dynamics' cache
        tip = self.rabbit.model.frames[self.rabbit.torso_tip_frame]
        if self.rabbit.model.names[tip.parentJoint] != "base_pitch":
            raise PlantError("plant: the torso_tip frame must be on the torso (joint base_pitch)")
        offset = tip.placement.translation
        self._tip_offset = (float(offset[0]), float(offset[2]))  # torso frame (x, z) [m]
        self._impact_data = self.rabbit.create_data()
        self._substeps = self.config.substeps
        self._tol = lcp.Tolerances()
        self._push = _Push()
        self._u = np.zeros(4)
        self._sticking: tuple | None = None   # (mode, push_on, StickingStages or None): _sticking_stages
        q0 = self.rabbit.standing_configuration(stance_width_m=0.3, knee_rad=0.3)
        self.reset(q0, np.zeros(NV), (True, True))

    # ---- state --------------------------------------------------------------------------
    def reset(self, q: np.ndarray, v: np.ndarray, in_contact: tuple[bool, bool], *, t_s: float = 0.0,
              sliding: tuple[int, int] = (0, 0)) -> None:
        """Start from (q, v) with the feet ``in_contact`` (left, right) sticking to the ground.

        On rigid ground the grounded feet are projected exactly onto z = 0 and to rest (minimum
        change of q, kinetic-energy-metric change of v); the state given must already be within
        1e-4 m and 1e-3 m/s of that. A grounded foot with ``sliding`` +1 (forward) or -1 slides
        instead: only its height and vertical velocity are constrained, its x velocity must not
        be against that direction.

        Raises:
            InitialStateError: a vector is malformed or not finite, a grounded foot is more than
                1e-4 m off the ground or moving faster than 1e-3 m/s (vertically, if it slides;
                a sliding foot moving against its direction), a free foot is below it.
        """
        q = _state_vector(q, "q")
        v = _state_vector(v, "v")
        if len(in_contact) != 2:
            raise InitialStateError(f"initial state: in_contact must be (left, right), got {in_contact!r}")
        if len(sliding) != 2 or any(d not in (-1, 0, 1) for d in sliding):
            raise InitialStateError(f"initial state: sliding must be (left, right) directions -1, 0 or +1, "
                                    f"got {sliding!r}")
        mode = ContactMode.from_contact(tuple(bool(c) for c in in_contact))  # type: ignore[arg-type]
        for leg in (0, 1):
            if sliding[leg] and in_contact[leg]:
                mode = mode.with_foot(leg, FootMode.SLIDE, int(sliding[leg]))
        if self.ground is not None:
            mode = ContactMode()  # the compliant ground has no contact constraints
        terms = self.dynamics.evaluate(q, v)
        for leg in (0, 1):
            x, z = terms.foot_position(leg)
            vel = terms.foot_velocity(leg)
            grounded = bool(in_contact[leg])
            if grounded and abs(z) > _CONTACT_TOLERANCE_M:
                raise InitialStateError(f"initial state: the {LEG_NAMES[leg]} foot is declared on the ground but is "
                                        f"at z = {z:.3e} m; put it within {_CONTACT_TOLERANCE_M:g} m of z = 0")
            if grounded and self.ground is None and mode.feet[leg] is FootMode.SLIDE:
                if abs(vel[1]) > _CONTACT_SPEED_TOLERANCE_MPS or mode.slide_dir[leg] * vel[0] < 0.0:
                    raise InitialStateError(f"initial state: the {LEG_NAMES[leg]} foot is declared sliding "
                                            f"{'forward' if mode.slide_dir[leg] > 0 else 'backward'} but moves at "
                                            f"{vel} m/s; it must move along the ground (|vz| within "
                                            f"{_CONTACT_SPEED_TOLERANCE_MPS:g} m/s) in that direction")
            elif grounded and self.ground is None and np.max(np.abs(vel)) > _CONTACT_SPEED_TOLERANCE_MPS:
                raise InitialStateError(f"initial state: the {LEG_NAMES[leg]} foot is declared on the ground but "
                                        f"moves at {vel} m/s; a sticking foot must be at rest (within "
                                        f"{_CONTACT_SPEED_TOLERANCE_MPS:g} m/s)")
            if not grounded and z < -_SIMULTANEOUS_TOUCHDOWN_M:
                raise InitialStateError(f"initial state: the {LEG_NAMES[leg]} foot is free but below the ground "
                                        f"(z = {z:.3e} m)")
        anchors = (terms.foot_position(0)[0], terms.foot_position(1)[0])
        if mode.grounded:
            q, v, terms = self.dynamics.project(q, v, mode, anchors)
        self._t = float(t_s)
        self._q, self._v, self._mode, self._anchors = q, v, mode, anchors
        self._terms: StateTerms | None = terms
        self._accel_cache: tuple[np.ndarray, np.ndarray] | None = None
        self._cache_push = False
        self._forces = np.zeros((2, 2))
        self._fallen = False
        self._push = _Push()
        self._u = np.zeros(4)
        self._sticking = None
        self._refresh_torque()
        # Compliant ground: a foot touches when it penetrates (at z = 0 it carries nothing yet).
        self._touching = (tuple(bool(c) for c in in_contact) if self.ground is None else
                          tuple(terms.foot_position(leg)[1] < 0.0 for leg in (0, 1)))
        self._slipping = (False, False)
        self._events: list[PlantEvent] = []
        self._transitions = 0
        self._forces = self._accel(self._terms)[1]

    @property
    def t_s(self) -> float:
        return self._t

    @property
    def q(self) -> np.ndarray:
        return self._q.copy()

    @property
    def v(self) -> np.ndarray:
        return self._v.copy()

    @property
    def mode(self) -> ContactMode:
        return self._mode

    @property
    def fallen(self) -> bool:
        return self._fallen

    @property
    def in_contact(self) -> tuple[bool, bool]:
        """(left, right) foot on the ground: the rigid contact mode, or penetration on compliant ground."""
        return self._mode.in_contact if self.ground is None else self._touching  # type: ignore[return-value]

    @property
    def forces(self) -> np.ndarray:
        """(2, 2) ground forces, row = (F_T, F_N) [N] per foot, at the current state with the held torque."""
        return self._forces.copy()

    def force_values(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """:attr:`forces` as floats, ((F_T, F_N) left, (F_T, F_N) right) [N], without the array copy."""
        (t0, n0), (t1, n1) = self._forces.tolist()
        return (t0, n0), (t1, n1)

    @property
    def motor_effort(self) -> np.ndarray:
        return self._u.copy()

    def joint_effort(self) -> np.ndarray:
        """Torque reaching each joint [N m]: motor torque minus gear friction at the current velocity."""
        return self._u - self.joint_friction.torque(self._v[3:])

    def energies(self) -> tuple[float, float]:
        """(kinetic, potential) energy [J]; potential m g z_com, zero at the ground."""
        return (self.rabbit.kinetic_energy(self._kin, self._q, self._v),
                self.rabbit.potential_energy(self._kin, self._q))

    def set_push(self, force_xz_n: np.ndarray, start_s: float, end_s: float) -> None:
        """A force (x, z) [N] at the hip over [start_s, end_s) (replaces any earlier push)."""
        self._push = _Push(np.array(force_xz_n, dtype=float), float(start_s), float(end_s))
        self._refresh_torque()

    # ---- one control period ---------------------------------------------------------------
    def step(self, effort_nm: np.ndarray, t_end_s: float) -> tuple[PlantEvent, ...]:
        """Integrate to ``t_end_s`` with the motor torques ``effort_nm`` (4,) [N m] held.

        The torques are applied as given (saturation is the caller's, see ``actuators.saturate``).
        Returns the events of the period in time order.

        Raises:
            PlantError: a non-finite torque, t_end_s not after the current time, a singular
                contact problem, a non-finite state, or contact chatter; the plant is then left
                as it was before the call.
        """
        u = np.asarray(effort_nm, dtype=float)
        ul = u.tolist() if u.shape == (4,) else None
        if ul is None or not math.isfinite(sum(ul)):  # a NaN or Inf makes the sum non-finite
            raise PlantError(f"plant step at t = {self._t:.6f} s: effort must be 4 finite torques, got {effort_nm!r}")
        if not t_end_s > self._t:
            raise PlantError(f"plant step: t_end_s = {t_end_s!r} is not after the plant time {self._t!r} s")
        snapshot = self._snapshot()
        self._events = []
        self._transitions = 0
        try:
            self._u = u.copy()
            self._refresh_torque(ul)
            if self._fallen and self.config.freeze_on_fall:
                self._t = float(t_end_s)
                return ()
            self._integrate(float(t_end_s))
        except Exception:
            self._restore(snapshot)
            raise
        return tuple(self._events)

    def _integrate(self, t_end: float) -> None:
        t0 = self._t
        n = self._substeps
        if self.ground is None:
            self._settle()
        for k in range(1, n + 1):
            t_sub = t_end if k == n else t0 + (t_end - t0) * k / n
            if self._push.start_s < self._push.end_s and self._t < self._push.end_s < t_sub:
                self._advance(self._push.end_s)  # the push stops inside this step: split it there
            self._advance(t_sub)
        self._t = t_end
        if self.ground is None:
            self._correct_drift()
        self._check_fall()
        frozen = self._fallen and self.config.freeze_on_fall
        self._forces = np.zeros((2, 2)) if frozen else self._accel(self._current_terms())[1]

    def _advance(self, t_target: float) -> None:
        """Integrate from the current time to ``t_target``, stopping at located events."""
        while t_target - self._t > 1e-15:
            start = self._current_terms()
            a0, f0 = self._accel(start)
            trial = self._rk4(start, a0, t_target - self._t)
            if self.ground is not None:
                self._commit(trial, t_target)
                self._compliant_events()
                continue
            if self._no_guard_violated(trial):
                self._commit(trial, t_target)
                continue
            violated = [g for g in self._guards(trial) if g[2] < 0.0]
            at_start = _Trial(0.0, start, a0, f0, self._push.active(self._t))
            t_hit, at, kind, leg = self._earliest_event(at_start, trial, violated)
            self._commit(at, self._t + t_hit)
            self._transition(kind, leg)
            self._settle()

    def _earliest_event(self, at_start: _Trial, trial: _Trial,
                        violated: list[tuple[str, int, float]]) -> tuple[float, _Trial, str, int]:
        """Locate each violated guard inside the step; the first one wins: (time into the step
        [s], the state just before it, kind, leg)."""
        start_values = {(kind, leg): value for kind, leg, value in self._guards(at_start)}
        best = None
        for kind, leg, value in violated:
            def guard(h: float, kind: str = kind, leg: int = leg) -> tuple[float, _Trial]:
                return self._guard_at(at_start, h, kind, leg)
            t_hit, at = locate_crossing(guard, max(0.0, start_values[(kind, leg)]), trial.h, value, trial, at_start,
                                        tolerance_s=self.config.event_time_tolerance_s)
            if best is None or t_hit < best[0]:
                best = (t_hit, at, kind, leg)
        assert best is not None
        return best

    # ---- integration pieces ---------------------------------------------------------------
    def _current_terms(self) -> StateTerms:
        if self._terms is None:
            self._terms = self.dynamics.evaluate(self._q, self._v)
        return self._terms

    def _refresh_torque(self, u: list | None = None) -> None:
        """Precompute B u, and B u plus the push, for the period (both are constant over it)."""
        if u is None:
            u = self._u.tolist()
        fx, fz = self._push.force_n.tolist()
        self._tau_motor = (0.0, 0.0, 0.0, *u)
        self._tau_pushed = (fx, fz, 0.0, *u)  # the hip is the base origin: J_hip^T F = (F_x, F_z, 0, ...)
        self._accel_cache = None
        cached = self._sticking    # (mode, push_on, StickingStages or None): kept, given the new torque
        if cached is not None and cached[2] is not None:
            cached[2].set_motor(self._tau_pushed if cached[1] else self._tau_motor)

    def _sticking_stages(self, push_on: bool):
        """The :class:`StickingStages` of the current mode and torque, or None (not single support sticking,
        or compliant ground). One is kept for the last (mode, push_on) asked for; :meth:`_refresh_torque`
        hands it each new torque (it depends on the torque only through its motor force)."""
        cached = self._sticking
        mode = self._mode
        if cached is not None and cached[0] is mode and cached[1] == push_on:
            return cached[2]
        stages = None
        if self.ground is None:
            stages = self.dynamics.stage_accelerator_values(mode, self.joint_friction,
                                                            self._tau_pushed if push_on else self._tau_motor)
        self._sticking = (mode, push_on, stages)
        return stages

    def _generalized_force(self, terms: StateTerms, push_on: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """Gamma (7,) = B (u - tau_friction) + push + compliant ground forces, and those ground forces (2, 2)."""
        tau = self.joint_friction.generalized_force(self._tau_pushed if push_on else self._tau_motor, terms.v)
        if self.ground is None:
            return tau, None
        forces = np.zeros((2, 2))
        for leg in (0, 1):
            x, z = terms.foot_position(leg)
            if z < 0.0:
                vel = terms.foot_velocity(leg)
                forces[leg] = self.ground.force(z, vel.item(1), vel.item(0))
                tau = tau + terms.jacobian(leg).T @ forces[leg]
        return tau, forces

    def _accel(self, terms: StateTerms) -> tuple[np.ndarray, np.ndarray]:
        """(qdd, ground forces) at ``terms`` with the held torque, push and contact mode."""
        p = self._push
        push_on = p.start_s <= self._t < p.end_s      # _Push.active
        if terms is self._terms and self._accel_cache is not None and self._cache_push == push_on:
            return self._accel_cache
        stages = self._sticking_stages(push_on)
        if stages is not None:
            qdd, forces = stages.solve(terms)
            if terms is self._terms:
                self._accel_cache, self._cache_push = (qdd, forces), push_on
            return qdd, forces
        tau, forces = self._generalized_force(terms, push_on)
        if self.ground is None:
            qdd, forces = self.dynamics.solve(terms, tau, self._mode)
        else:
            qdd, _ = self.dynamics.solve(terms, tau, self._mode)
        if terms is self._terms:
            self._accel_cache, self._cache_push = (qdd, forces), push_on
        return qdd, forces

    def _stage_force(self, v: np.ndarray, push_on: bool) -> np.ndarray:
        """Gamma for an RK4 stage on rigid ground: B (u - tau_friction(v)) (+ push)."""
        return self.joint_friction.generalized_force(self._tau_pushed if push_on else self._tau_motor, v)

    def _rk4(self, start: StateTerms, a0: np.ndarray, h: float) -> _Trial:
        p = self._push
        push_on = p.start_s <= self._t < p.end_s      # _Push.active
        mode = self._mode
        dyn = self.dynamics
        if self.ground is None:   # B (u - tau_friction(v)) (+ push): _stage_force
            motor = self._tau_pushed if push_on else self._tau_motor
            stages = self._sticking_stages(push_on)
            if stages is not None:    # single support, sticking: the stages on floats (the same arithmetic)
                ql, vl = rk4_step_values(start.q.tolist(), start.v.tolist(), a0.tolist(), h, stages)
                self._check_finite(ql, vl, mode)
                end, qdd, f = stages.end(ql, vl)
                return _Trial(h, end, qdd, f, push_on)
            accel = dyn.stage_accelerator(mode, self.joint_friction, motor)
        else:
            def accel(q: np.ndarray, v: np.ndarray) -> np.ndarray:
                terms = dyn.evaluate(q, v)
                return dyn.solve(terms, self._generalized_force(terms, push_on)[0], mode)[0]

        q1, v1 = rk4_step(start.q, start.v, a0, h, accel)
        self._check_finite(q1.tolist(), v1.tolist(), mode)
        end = dyn.evaluate(q1, v1)
        tau, forces = self._generalized_force(end, push_on)
        qdd, f = dyn.solve(end, tau, mode)
        return _Trial(h, end, qdd, forces if self.ground is not None else f, push_on)

    def _check_finite(self, q: list, v: list, mode: ContactMode) -> None:
        norm2 = 0.0
        for x in q:
            norm2 += x * x
        for x in v:
            norm2 += x * x
        if not math.isfinite(norm2):  # any NaN or Inf in the state makes the sum non-finite
            raise PlantError(f"plant: the state became non-finite integrating from t = {self._t:.6f} s "
                             f"(mode {mode.describe()}); refusing to continue")

    def _commit(self, trial: _Trial, t_new: float) -> None:
        self._q, self._v = trial.terms.q, trial.terms.v
        self._terms = trial.terms
        self._accel_cache, self._cache_push = (trial.accel, trial.forces), trial.push_on
        self._t = t_new

    # ---- guards and transitions (rigid ground) ----------------------------------------------
    def _guards(self, trial: _Trial) -> list[tuple[str, int, float]]:
        """(kind, leg, value) for every active guard; an event happens where value turns negative."""
        out = []
        mu = self.friction_coefficient
        feet = self._mode.feet
        forces = None
        for leg in (0, 1):
            foot = feet[leg]
            if foot is FootMode.FREE:
                out.append((ev.IMPACT, leg, trial.terms.foot_position(leg)[1]))
                continue
            if forces is None:
                forces = trial.forces.tolist()
            f_t, f_n = forces[leg]
            out.append((ev.LIFTOFF, leg, f_n))
            if foot is FootMode.STICK:
                out.append((ev.SLIP, leg, mu * f_n - abs(f_t)))
            else:
                out.append((ev.STICK, leg, self._mode.slide_dir[leg] * trial.terms.foot_velocity(leg)[0]))
        return out

    def _no_guard_violated(self, trial: _Trial) -> bool:
        """No guard of :meth:`_guards` is negative at ``trial``: for one sticking and one free foot (walking's
        every step) the same three values -- the free foot's height, the sticking foot's F_N and
        mu F_N - |F_T| -- computed and compared (``< 0.0``, so a NaN is not an event, as in ``_advance``)
        without building the list; any other mode asks :meth:`_guards`."""
        mode = self._mode
        stuck = mode.stuck
        if len(stuck) != 1 or mode.sliding or len(mode.grounded) != 1:
            return not any(g[2] < 0.0 for g in self._guards(trial))
        leg = stuck[0]
        if trial.terms.foot_position(1 - leg)[1] < 0.0:   # IMPACT of the free foot
            return False
        f_t, f_n = trial.forces[leg].tolist()
        return not (f_n < 0.0 or self.friction_coefficient * f_n - abs(f_t) < 0.0)   # LIFTOFF, SLIP

    def _guard_at(self, at_start: _Trial, h: float, kind: str, leg: int) -> tuple[float, _Trial]:
        trial = self._rk4(at_start.terms, at_start.accel, h)
        for k, lg, value in self._guards(trial):
            if k == kind and lg == leg:
                return value, trial
        raise AssertionError("guard vanished")  # pragma: no cover - the mode does not change while locating

    def _record(self, kind: str, leg: int | None, detail: str = "") -> None:
        self._events.append(PlantEvent(kind, float(self._t), leg, detail))
        if kind != ev.FALL:
            self._transitions += 1
            if self._transitions > self.config.max_transitions_per_period:
                raise PlantError(f"plant: more than {self.config.max_transitions_per_period} contact changes in "
                                 f"one period at t = {self._t:.6f} s (chatter); last: {kind} "
                                 f"{LEG_NAMES[leg] if leg is not None else ''}, mode {self._mode.describe()}")

    def _set_mode(self, mode: ContactMode) -> None:
        self._mode = mode
        self._accel_cache = None

    def _transition(self, kind: str, leg: int) -> None:
        """An event located by its guard: the contact set it points to, confirmed (or corrected) by the
        complementarity problem of :meth:`_settle`."""
        if kind == ev.IMPACT:
            self._touchdown(leg)
            return
        mode = self._mode
        if kind == ev.LIFTOFF:
            self._settle(mode.with_foot(leg, FootMode.FREE))
        elif kind == ev.SLIP:
            # Friction lacking in the direction of the needed F_T: the foot slides the other way.
            f_t = self._accel(self._current_terms())[1][leg, 0]
            self._settle(mode.with_foot(leg, FootMode.SLIDE, -1 if f_t > 0 else 1))
        elif kind == ev.STICK:
            self._settle(mode.with_foot(leg, FootMode.STICK), at_rest=(leg,))

    def _set_anchor(self, leg: int, x: float) -> None:
        anchors = list(self._anchors)
        anchors[leg] = x
        self._anchors = (anchors[0], anchors[1])

    def _touchdown(self, leg: int) -> None:
        """A free foot reached the ground: the impact's complementarity problem (:mod:`.impact`) gives the
        velocity after it and the contact set; a foot it leaves at the ground at less than ``rest_mps``
        rests there (the acceleration-level problem of :meth:`_settle`, which follows, decides)."""
        terms = self._current_terms()
        striking = [leg] + [j for j in (0, 1) if j != leg and self._mode.feet[j] is FootMode.FREE
                            and terms.foot_position(j)[1] < _SIMULTANEOUS_TOUCHDOWN_M
                            and terms.foot_velocity(j)[1] < 0.0]
        before = self._mode
        # D_e and the feet's Jacobian at the touchdown state: the dynamics' (the same Pinocchio passes at the
        # same q as on a data of its own, so the same numbers), made contiguous as the model's copies are
        E = np.vstack((terms.jacobian(0), terms.jacobian(1)))
        outcome = resolve_impact(self.rabbit, self._impact_data, self._q, self._v, striking, before,
                                 self.friction_coefficient, self._tol,
                                 mass_matrix=self.dynamics.mass_matrix(terms), feet_jacobian=E)
        mode = outcome.mode
        for j in (0, 1):
            if mode.feet[j] is not FootMode.FREE or (j not in striking and before.feet[j] is FootMode.FREE):
                continue
            vx, vz = (E[2 * j:2 * j + 2] @ outcome.v_plus).tolist()   # RabbitModel.foot_velocity
            if vz < self._tol.rest_mps:
                mode = (mode.with_foot(j, FootMode.STICK) if abs(vx) < self._tol.rest_mps
                        else mode.with_foot(j, FootMode.SLIDE, 1 if vx > 0 else -1))
        for j in sorted(striking):
            self._record(ev.IMPACT, j)
        for j in (0, 1):
            old, new = (before.feet[j], before.slide_dir[j]), (mode.feet[j], mode.slide_dir[j])
            if new[0] is FootMode.SLIDE and (old != new or j in striking):
                self._record(ev.SLIP, j)
            elif new[0] is FootMode.FREE and old[0] is not FootMode.FREE:
                self._record(ev.LIFTOFF, j)
            elif new[0] is FootMode.STICK and old[0] is FootMode.SLIDE:
                self._record(ev.STICK, j)
        for j in mode.grounded:
            if before.feet[j] is not FootMode.STICK:   # a foot that stuck before keeps its contact point
                self._set_anchor(j, terms.foot_position(j)[0])
        self._set_mode(mode)
        q, v, terms = self.dynamics.project(self._q, outcome.v_plus, mode, self._anchors)
        self._q, self._v, self._terms = q, v, terms

    def _settle(self, preferred: ContactMode | None = None, at_rest: tuple[int, ...] = ()) -> None:
        """Make the contact set consistent at the current instant: the acceleration-level complementarity
        problem of the grounded feet (:mod:`.complementarity`: sticking feet inside the friction cone,
        normal forces >= 0, released feet accelerating up, feet starting to slide the way friction
        opposes). ``preferred`` is the set an event points to (default: the current one); it is kept
        when consistent, otherwise the rule of :func:`.complementarity.choose` picks one. When no set
        is consistent (Painleve) the sliding feet undergo a tangential impact. Changes are events."""
        for _ in range(4):   # at most: a tangential impact, then the settled set after it
            before = self._mode
            grounded = before.grounded
            if not grounded:
                return
            terms = self._current_terms()
            moving = self._moving(terms, at_rest)
            if preferred is None and self._still_consistent(moving):
                return
            reference = preferred if preferred is not None else before
            A, c, _ = self._delassus(terms)
            pick, candidates = lcp.solve_and_choose(A, c, grounded, moving, before, reference,
                                                    self.friction_coefficient, self._tol)
            if pick is not None:
                self._apply_mode(pick.mode, before)
                return
            self._tangential_impact(terms, candidates)
            preferred, at_rest = None, ()
        raise PlantError(f"plant at t = {self._t:.6f} s: the contact set ({self._mode.describe()}) does not settle "
                         "after a tangential impact")

    def _moving(self, terms: StateTerms, at_rest: tuple[int, ...]) -> tuple[int, int]:
        """Per foot, the sign of a sliding foot's x velocity; 0 for a foot at rest (sticking, or sliding
        slower than the tolerance, or named in ``at_rest``) or in the air."""
        if self._mode.slide_dir == (0, 0):   # no direction given: no foot moves (the loop's answer)
            return 0, 0
        out = [0, 0]
        for leg in self._mode.grounded:
            s = self._mode.slide_dir[leg]
            if s and leg not in at_rest and s * terms.foot_velocity(leg)[0] > self._tol.velocity_mps:
                out[leg] = s
        return out[0], out[1]

    def _still_consistent(self, moving: tuple[int, int]) -> bool:
        """The cheap check of the current set from its forces alone (sticking and moving sliding feet);
        a foot at slip onset needs its acceleration: the full problem then."""
        forces = self._accel(self._current_terms())[1].tolist()
        tol, mu = self._tol.force_n, self.friction_coefficient
        for leg in self._mode.grounded:
            f_t, f_n = forces[leg]
            if f_n < -tol:
                return False
            foot = self._mode.feet[leg]
            if foot is FootMode.STICK and abs(f_t) > mu * f_n + tol:
                return False
            if foot is FootMode.SLIDE and not moving[leg]:
                return False
        return True

    def _delassus(self, terms: StateTerms) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A = E D^-1 E^T (4, 4), the feet's accelerations without ground forces c (4,), and D^-1 E^T (7, 4);
        rows/columns (x, z) of the left then the right foot."""
        tau, _ = self._generalized_force(terms, self._push.active(self._t))
        E = np.vstack((terms.jacobian(0), terms.jacobian(1)))
        rhs = np.column_stack((E.T, tau - self.dynamics.nonlinear_effects(terms)))
        sol = solve(self.dynamics.mass_matrix(terms), rhs)
        Minv_Et = sol[:, :4]
        c = E @ sol[:, 4] + np.concatenate((terms.foot_bias(0), terms.foot_bias(1)))
        return E @ Minv_Et, c, Minv_Et

    def _apply_mode(self, mode: ContactMode, before: ContactMode) -> None:
        terms = self._current_terms()
        self._set_mode(mode)
        for leg in (0, 1):
            old, new = (before.feet[leg], before.slide_dir[leg]), (mode.feet[leg], mode.slide_dir[leg])
            if old == new:
                continue
            if new[0] is FootMode.FREE:
                self._record(ev.LIFTOFF, leg)
            elif new[0] is FootMode.STICK:
                self._set_anchor(leg, terms.foot_position(leg)[0])
                self._record(ev.STICK, leg)
            else:
                self._record(ev.SLIP, leg)

    def _tangential_impact(self, terms: StateTerms, candidates: list) -> None:
        """No contact set is consistent (Painleve): the feet's tangential motion is stopped by an impulse,
        the most dissipative solution of the velocity-level complementarity problem."""
        before = self._mode
        grounded = before.grounded
        why = "; ".join(f"{c.mode.describe()}: {', '.join(c.violations)}" for c in candidates)
        A, _, Minv_Et = self._delassus(terms)
        u = np.concatenate((terms.foot_velocity(0), terms.foot_velocity(1)))
        solutions = lcp.velocity_modes(A, u, grounded, before, self.friction_coefficient, self._tol)
        best = max(solutions, key=lambda s: lcp.dissipation_j(s, A), default=None)
        if best is None or float(np.abs(best.forces).max()) < 1e-12:
            raise PlantError(f"plant at t = {self._t:.6f} s: no contact set of {before.describe()} is consistent "
                             f"and no impulse resolves it (the feet are at rest); tried {why}")
        v_plus = self._v + Minv_Et @ best.forces.reshape(4)
        for leg in grounded:
            if float(np.abs(best.forces[leg]).max()) >= 1e-12:
                self._record(ev.TANGENTIAL_IMPACT, leg, "no consistent contact set (Painleve)")
        self._apply_mode(best.mode, before)
        q, v, terms = self.dynamics.project(self._q, v_plus, self._mode, self._anchors)
        self._q, self._v, self._terms = q, v, terms
        self._accel_cache = None

    def _correct_drift(self) -> None:
        """Project the state back onto the contact manifold when a grounded foot has drifted off it by more
        than ``drift_tolerance_m`` (m, or m/s): :meth:`PlantDynamics.drift`."""
        if not self._mode.grounded:
            return
        pos, vel = self.dynamics.drift(self._current_terms(), self._mode, self._anchors)
        if max(pos, vel) > self.config.drift_tolerance_m:
            self._q, self._v, self._terms = self.dynamics.project(self._q, self._v, self._mode, self._anchors)
            self._accel_cache = None

    # ---- compliant-ground events, falls -------------------------------------------------------
    def _compliant_events(self) -> None:
        terms = self._current_terms()
        touching, slipping = [], []
        for leg in (0, 1):
            on = terms.foot_position(leg)[1] < 0.0
            slip = on and abs(terms.foot_velocity(leg)[0]) > self.config.compliant_slip_report_mps
            if on != self._touching[leg]:
                self._record(ev.TOUCHDOWN if on else ev.LIFTOFF, leg)
            if slip and not self._slipping[leg]:
                self._record(ev.SLIP, leg)
            touching.append(on)
            slipping.append(slip)
        self._touching = (touching[0], touching[1])
        self._slipping = (slipping[0], slipping[1])

    def _check_fall(self) -> None:
        if self._fallen:
            return
        c = self.config
        terms = self._current_terms()
        if (self._q.item(IZ) >= c.fall_hip_height_m and self._torso_tip_height() >= c.fall_torso_tip_height_m
                and terms.knee_height(0) >= c.fall_knee_height_m and terms.knee_height(1) >= c.fall_knee_height_m):
            return   # the common case, decided by the same comparisons (a NaN height goes on to the loop)
        checks = [("hip", float(self._q[IZ]), c.fall_hip_height_m),
                  ("torso tip", self._torso_tip_height(), c.fall_torso_tip_height_m),
                  ("left knee", terms.knee_height(0), c.fall_knee_height_m),
                  ("right knee", terms.knee_height(1), c.fall_knee_height_m)]
        for name, z, limit in checks:
            if z < limit:
                self._fallen = True
                self._record(ev.FALL, None, f"{name} below {limit:g} m")
                if c.freeze_on_fall:
                    self._v = np.zeros(NV)
                    self._terms = None
                    self._accel_cache = None
                return

    def _torso_tip_height(self) -> float:
        """z of the torso tip [m]: the hip plus the tip's offset in the torso frame turned by the pitch."""
        pitch = self._q.item(IPITCH)
        ox, oz = self._tip_offset
        return self._q.item(IZ) - math.sin(pitch) * ox + math.cos(pitch) * oz

    # ---- snapshot / restore (a failed step leaves the plant as it was) -------------------------
    def _snapshot(self) -> tuple:
        """(t, q, v, mode, anchors, forces, fallen, touching, slipping, u): what a failed step restores."""
        return (self._t, self._q, self._v, self._mode, self._anchors, self._forces, self._fallen,
                self._touching, self._slipping, self._u)

    def _restore(self, s: tuple) -> None:
        (self._t, self._q, self._v, self._mode, self._anchors, self._forces, self._fallen, self._touching,
         self._slipping, self._u) = s
        self._refresh_torque()
        self._terms = None
        self._accel_cache = None


def _state_vector(x: np.ndarray, name: str) -> np.ndarray:
    try:
        arr = np.array(x, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InitialStateError(f"initial state: {name} must be 7 numbers, got {x!r}") from None
    if arr.shape != (NV,):
        raise InitialStateError(f"initial state: {name} has {arr.size} values, expected 7 (URDF joint order)")
    if not np.all(np.isfinite(arr)):
        raise InitialStateError(f"initial state: {name} is not finite: {arr}")
    return arr
