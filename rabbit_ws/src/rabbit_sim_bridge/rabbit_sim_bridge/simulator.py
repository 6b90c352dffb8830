"""The simulator core the bridge node wraps: RABBIT's plant, its sensors and its command path.

A lockstep cycle, as on the dSPACE board (docs/CONVENTIONS.md, "Time"):

    reading = sim.read_sensors()          # sample k, taken at t_k = k * period
    sim.apply_command(reading.cycle, tau) # the command answering sample k (validated, saturated)
    report = sim.step()                   # integrate [t_k, t_k+1) with the held command; k -> k + 1

The held command is zero torque until a command is accepted. A rejected command
(NaN/Inf, wrong length, wrong cycle) changes nothing: the previously held command stays
in force, and the rejection is counted with its reason. Several accepted commands for
the same cycle: the last one wins. Same inputs give bit-identical results (no clock is
read, the only randomness is the seeded switch bounce).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, Mapping, Sequence

import numpy as np

from rabbit_description.model import ACTUATED, HIP, IPITCH, KNEE, RabbitModel
from rabbit_description.parameters import RabbitParameters, load_parameters
from rabbit_description.urdf import ACTUATED_JOINTS
from rabbit_sim_bridge.config import PUSH_LIMITS
from rabbit_sim_bridge.io.sensors import RawReading, SensorConfig, SensorSuite
from rabbit_sim_bridge.plant.actuators import saturate
from rabbit_sim_bridge.plant.config import PlantConfig
from rabbit_sim_bridge.plant.errors import ConfigError, InitialStateError, InputError
from rabbit_sim_bridge.plant.events import SATURATED, PlantEvent
from rabbit_sim_bridge.plant.hybrid import HybridPlant
from rabbit_sim_bridge.plant.states import pinned_state, standing_state


@dataclass(frozen=True)
class SimConfig:
    """Everything the simulator needs besides the robot's parameters."""

    period_s: float = 0.0015      # control period = sensor sample period [s] (seed: 1.5 ms)
    seed: int = 0                 # seeds the contact-switch bounce
    plant: PlantConfig = field(default_factory=PlantConfig)
    sensors: SensorConfig = field(default_factory=SensorConfig)

    def __post_init__(self) -> None:
        if isinstance(self.period_s, bool) or not isinstance(self.period_s, (int, float)) \
                or not math.isfinite(self.period_s) or self.period_s <= 0:
            raise ConfigError(f"SimConfig.period_s: must be a positive number of seconds, got {self.period_s!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"SimConfig.seed: must be a whole number >= 0, got {self.seed!r}")

    @staticmethod
    def from_mapping(values: Mapping[str, Any]) -> "SimConfig":
        """Build from flat settings (e.g. ROS parameters): ``period_s``, ``seed``, and any field
        of PlantConfig or SensorConfig by its name (``ground``, ``joint_friction``, ``bounce_s`` ...).

        Raises:
            ConfigError: an unknown name, or an invalid value (the message names the field).
        """
        plant_names = {f.name for f in fields(PlantConfig)}
        sensor_names = {f.name for f in fields(SensorConfig)}
        top, plant, sensors = {}, {}, {}
        for name, value in values.items():
            if name in ("period_s", "seed"):
                top[name] = value
            elif name in plant_names:
                plant[name] = value
            elif name in sensor_names:
                sensors[name] = value
            else:
                raise ConfigError(f"simulator setting {name!r} is unknown; known: period_s, seed, "
                                  f"{', '.join(sorted(plant_names | sensor_names))}")
        return SimConfig(plant=PlantConfig(**plant), sensors=SensorConfig(**sensors), **top)


def leg_link_overrides(rabbit: RabbitModel, params: RabbitParameters) -> None:
    """Give the plant's Pinocchio model one leg's links from ``params.leg_links`` (per-leg perturbations).

    The URDF (and so RabbitModel) has one femur and one tibia for both legs; each overridden
    link's spatial inertia is taken from a model generated with that link on both legs.
    """
    import dataclasses
    for name, link in params.leg_links:
        side, kind = name.split("_")
        ref = RabbitModel(dataclasses.replace(params, leg_links=(), **{kind: link}))
        jid = rabbit.model.getJointId(f"{side}_{'hip' if kind == 'femur' else 'knee'}")
        rabbit.model.inertias[jid] = ref.model.inertias[jid].copy()
    rabbit.total_mass_kg = float(sum(inertia.mass for inertia in rabbit.model.inertias))


@dataclass(frozen=True)
class InitialState:
    """A state to start from: q (7) [m, rad], v (7) [m/s, rad/s], feet on the ground (left, right)."""

    q: tuple[float, ...]
    v: tuple[float, ...]
    in_contact: tuple[bool, bool]


@dataclass(frozen=True)
class CommandCheck:
    """The verdict on one MotorCommand."""

    accepted: bool
    reason: str                                      # empty when accepted
    effort_nm: tuple[float, float, float, float]     # the held command after this call (saturated)
    saturated: tuple[bool, bool, bool, bool]         # joints clipped to the torque limit by this command


@dataclass(frozen=True)
class StepReport:
    """One integrated period."""

    cycle: int                        # the new sensor cycle (k + 1)
    time_s: float                     # its time [s]
    events: tuple[PlantEvent, ...]    # plant events in time order, then "saturated <joint>" notes
    saturated: tuple[str, ...]        # joints whose held command exceeded the limit this period
    forces: tuple[tuple[float, float], tuple[float, float]]  # (F_T, F_N) [N] per foot at the period's end


@dataclass(frozen=True)
class Truth:
    """Ground truth at the current sample (rabbit_msgs/PlantState and the simulator's JointState)."""

    cycle: int
    time_s: float
    q: tuple[float, ...]                        # (7) [m, rad], URDF order
    v: tuple[float, ...]                        # (7) [m/s, rad/s]
    motor_effort: tuple[float, ...]             # (4) held command after saturation [N m]
    applied_effort: tuple[float, ...]           # (4) reaching the joints: saturated command - gear friction [N m]
    in_contact: tuple[bool, bool]
    normal_force: tuple[float, float]           # [N]
    tangential_force: tuple[float, float]       # [N] (world x)
    kinetic_energy: float                       # [J]
    potential_energy: float                     # [J] m g z_com
    contact_modes: tuple[str, str]              # rigid: "free" / "stick" / "slide"; compliant: "free" / "ground"
    fallen: bool
    events: tuple[str, ...]                     # events of the last step, as rabbit_msgs/PlantState.events


@dataclass
class Counters:
    """Cumulative command counters (rabbit_msgs/BridgeStatus)."""

    applied: int = 0
    rejected: int = 0
    saturated: int = 0        # joint-periods during which the held command exceeded the torque limit
    last_error: str = ""


class Simulator:
    """RABBIT and its dSPACE board in one object: step it, read it, command it."""

    def __init__(self, config: SimConfig | None = None, params: RabbitParameters | None = None) -> None:
        self.config = config if config is not None else SimConfig()
        self.params = params if params is not None else load_parameters()
        self.plant = HybridPlant(self.params, self.config.plant)
        if self.params.leg_links:
            leg_link_overrides(self.plant.rabbit, self.params)
        self.sensors = SensorSuite(self.params, self.config.sensors, seed=self.config.seed)
        self.counters = Counters()
        self._pushes = self.config.sensors.push_list   # DisturbanceConfig (io/faults.py): scheduled pushes
        self.pushes_applied: list = []                 # (cycle, push text) as applied
        self.reset()

    # ---- initial states -------------------------------------------------------------------
    def standing_state(self, *, stance_width_m: float = 0.3, knee_rad: float = 0.3, pitch_rad: float = 0.0,
                       height_m: float = 0.0) -> InitialState:
        """A symmetric open stance at rest (the default start), or held ``height_m`` above the ground."""
        q, v, c = standing_state(self.plant.rabbit, stance_width_m=stance_width_m, knee_rad=knee_rad,
                                 pitch_rad=pitch_rad, height_m=height_m)
        return InitialState(tuple(q.tolist()), tuple(v.tolist()), c)

    def pinned_state(self, stance_leg: int, angles_rad: Sequence[float], rates_radps: Sequence[float], *,
                     foot_x_m: float = 0.0) -> InitialState:
        """Single support on ``stance_leg`` from the five angles (base_pitch and the four joints) and rates."""
        q, v, c = pinned_state(self.plant.rabbit, stance_leg, angles_rad, rates_radps, foot_x_m=foot_x_m)
        return InitialState(tuple(q.tolist()), tuple(v.tolist()), c)

    def reset(self, initial: InitialState | None = None) -> None:
        """Back to cycle 0 at ``initial`` (default: standing) with a zero held command; counters kept.

        Raises:
            InitialStateError: the state is malformed or inconsistent with its contact set.
        """
        given = initial is not None
        if initial is None:
            initial = self.standing_state()
        if not isinstance(initial, InitialState):
            raise InitialStateError(f"reset: expected an InitialState, got {type(initial).__name__}")
        if given and self.config.sensors.perturbs_start:   # a start given (the walk's): moved off as configured
            initial = self.perturbed_start(initial)
        self.plant.reset(np.array(initial.q, dtype=float), np.array(initial.v, dtype=float),
                         tuple(initial.in_contact))  # type: ignore[arg-type]
        self._cycle = 0
        self._held = np.zeros(4)
        self._held_saturated = (False, False, False, False)
        self._last_events: tuple[PlantEvent, ...] = ()
        self._truth: Truth | None = None
        self.sensors.reset(self.plant.q, self._contact_truth(), 0.0)
        self._reading: RawReading | None = None
        if self._pushes:
            self._push_next = 0
            self._impacts = 0
            self._stance = 0 if (initial.in_contact[0] and not initial.in_contact[1]) else 1 \
                if (initial.in_contact[1] and not initial.in_contact[0]) else -1
            self._theta_range = self.config.sensors.push_theta_range_rad
            self._theta_last: dict = {}

    def move_to(self, state: InitialState) -> None:
        """The plant put on ``state`` at the current sample, nothing else changed (cycle, held
        command, pushes, sensors' memory): a perturbation for numerical analysis (hzd/closed_loop.py).
        The next reading and truth are taken on the new state."""
        self.plant.reset(np.array(state.q, dtype=float), np.array(state.v, dtype=float), tuple(state.in_contact),
                         t_s=self.time_s)
        self._reading = None
        self._truth = None

    def perturbed_start(self, initial: InitialState) -> InitialState:
        """``initial`` moved off by DisturbanceConfig's initial_offset_rad / _rad_s (stance foot kept pinned).

        Raises:
            InitialStateError: the start is not in single support.
        """
        c = initial.in_contact
        if bool(c[0]) == bool(c[1]):
            raise InitialStateError("initial_offset_rad / initial_offset_rad_s: a perturbed start needs a single-"
                                    f"support initial state (e.g. start orbit), got feet on the ground {c}")
        st = 0 if c[0] else 1
        sw = 1 - st
        idx = (IPITCH, HIP[st], KNEE[st], HIP[sw], KNEE[sw])
        q, v = np.array(initial.q, dtype=float), np.array(initial.v, dtype=float)
        dq, dv = self.config.sensors.initial_offset_rad, self.config.sensors.initial_offset_rad_s
        angles = [q[i] + d for i, d in zip(idx, dq)]
        rates = [v[i] + d for i, d in zip(idx, dv)]
        order = (IPITCH,) + tuple(ACTUATED)     # pinned_state's (base_pitch, left_hip, left_knee, right_hip, ...)
        a = [angles[idx.index(i)] for i in order]
        r = [rates[idx.index(i)] for i in order]
        foot_x = float(self.plant.rabbit.foot_positions(self.plant.rabbit.create_data(), q)[st][0])
        return self.pinned_state(st, a, r, foot_x_m=foot_x)

    def _scheduled_push(self) -> None:
        """DisturbanceConfig.pushes: count the plant's impacts, measure the stance leg's phase s, push."""
        p = self.plant
        for e in self._last_events:
            if e.kind in ("impact", "touchdown") and e.leg is not None and e.leg != self._stance:
                old = self._stance
                if old >= 0:
                    self._theta_last["minus"] = self._theta(old)
                self._stance = int(e.leg)
                self._impacts += 1
                self._theta_last["plus"] = self._theta(self._stance)
        while self._push_next < len(self._pushes):
            push = self._pushes[self._push_next]
            if push.step < self._impacts:       # its step is over (e.g. it fell earlier): skipped
                self._push_next += 1
                continue
            if push.step > self._impacts or self._stance < 0:
                return
            if self._theta_range is not None:
                tp, tm = self._theta_range
            else:
                tp, tm = self._theta_last.get("plus"), self._theta_last.get("minus")
                if tp is None or tm is None:
                    tm = -tp if tp is not None else None
                if tp is None or tm is None or tm == tp:
                    return
            s = (self._theta(self._stance) - tp) / (tm - tp)
            if s < push.s:
                return
            p.set_push(np.array([push.force_n, 0.0]), self.time_s, self.time_s + push.duration_s)
            self.pushes_applied.append((self._cycle, push.text()))
            self._push_next += 1

    def _theta(self, leg: int) -> float:
        r = self.plant.rabbit
        if not hasattr(self, "_theta_data"):
            self._theta_data = r.create_data()
        return float(r.virtual_leg_angle(self._theta_data, self.plant.q, leg))

    def perturbations(self) -> dict:
        """What this simulator applies beyond the nominal plant and perfect sensors (compact, JSON-able)."""
        from rabbit_sim_bridge.io.faults import applied
        out = {k: v for k, v in applied(self.config.sensors).items()}
        if self.params.origin.endswith("(perturbed)"):
            out["plant_total_mass_kg"] = self.params.total_mass_kg
        if self.pushes_applied:
            out["pushes_applied"] = [f"cycle {c}: {t}" for c, t in self.pushes_applied]
        return out

    # ---- time ------------------------------------------------------------------------------
    @property
    def cycle(self) -> int:
        """Index k of the current sensor sample."""
        return self._cycle

    @property
    def time_s(self) -> float:
        """t_k = k * period [s]."""
        return self._cycle * self.config.period_s

    # ---- sensing ---------------------------------------------------------------------------
    def _contact_truth(self) -> tuple[bool, bool]:
        if self.plant.ground is None:
            return self.plant.in_contact
        f_n = self.plant.forces[:, 1]
        thr = self.config.sensors.switch_force_threshold_n
        return (bool(f_n[0] > thr), bool(f_n[1] > thr))

    def read_sensors(self) -> RawReading:
        """The raw sample of the current cycle (the same object if read twice in a cycle)."""
        if self._reading is None:
            if self._pushes:
                self._scheduled_push()
            self._reading = self.sensors.read(self._cycle, self.time_s, self.plant.q, self._contact_truth())
        return self._reading

    # ---- commanding ------------------------------------------------------------------------
    def apply_command(self, cycle: int, effort: Sequence[float], *, counted: bool = True) -> CommandCheck:
        """Validate the command answering sample ``cycle``; hold it (saturated) if valid.

        Rejected -- with a counted reason, the previous command still held -- when ``cycle``
        is not the current cycle or ``effort`` is not 4 finite numbers. ``counted`` = False: a
        torque that is not a command (the bridge's watchdog), not counted in ``applied``.
        """
        reason = self._command_problem(cycle, effort)
        if reason:
            self.counters.rejected += 1
            self.counters.last_error = reason
            held = tuple(self._held.tolist())
            return CommandCheck(False, reason, held, (False, False, False, False))  # type: ignore[arg-type]
        sat = saturate(np.array([float(e) for e in effort]), self.plant.torque_limit_nm)
        self._held = np.array(sat.effort_nm)
        self._held_saturated = sat.saturated
        if counted:
            self.counters.applied += 1
        return CommandCheck(True, "", sat.effort_nm, sat.saturated)

    def _command_problem(self, cycle: int, effort: Sequence[float]) -> str:
        where = f"command for cycle {cycle!r} (current cycle {self._cycle})"
        if isinstance(cycle, bool) or not isinstance(cycle, (int, np.integer)) or int(cycle) != self._cycle:
            return f"{where}: wrong cycle; a command must answer the current sensor sample"
        try:
            values = [e for e in effort]
        except TypeError:
            return f"{where}: effort is not a sequence of 4 numbers ({type(effort).__name__})"
        if len(values) != 4:
            return f"{where}: effort has {len(values)} values, expected 4 ({', '.join(ACTUATED_JOINTS)})"
        for name, e in zip(ACTUATED_JOINTS, values):
            if isinstance(e, bool) or not isinstance(e, (int, float, np.integer, np.floating)):
                return f"{where}: effort for {name} is not a number ({e!r})"
            if not math.isfinite(float(e)):
                return f"{where}: effort for {name} is {float(e)} (not finite)"
        return ""

    def push(self, force_xz_n: Sequence[float], duration_s: float) -> None:
        """Push the hip with (F_x, F_z) [N] for ``duration_s`` [s] from the current sample on.

        Raises:
            InputError: a force that is not 2 finite numbers or has a component beyond
                PUSH_LIMITS (a push the plant cannot represent, e.g. 1e308 N, would make its
                state non-finite), or a duration outside [0, PUSH_LIMITS[1]].
        """
        bound, longest = PUSH_LIMITS
        f = np.asarray(force_xz_n, dtype=float).reshape(-1)
        if f.shape != (2,) or not np.all(np.isfinite(f)):
            raise InputError(f"push at cycle {self._cycle}: force must be 2 finite numbers (x, z) [N], "
                                    f"got {force_xz_n!r}")
        if not np.all(np.abs(f) <= bound):
            raise InputError(f"push at cycle {self._cycle}: force ({float(f[0])!r}, {float(f[1])!r}) N refused: "
                             f"each component within +-{bound:g} N (the scheduled push's range)")
        if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and 0 <= duration_s <= longest):
            raise InputError(f"push at cycle {self._cycle}: duration_s must be in [0, {longest:g}] s, "
                             f"got {duration_s!r}")
        self.plant.set_push(f, self.time_s, self.time_s + float(duration_s))

    # ---- stepping --------------------------------------------------------------------------
    def step(self) -> StepReport:
        """Integrate one period with the held command; the cycle advances by one.

        Raises:
            PlantError: the plant cannot integrate (non-finite state, singular contact,
                chatter); the simulator is left at the current cycle.
        """
        t_end = (self._cycle + 1) * self.config.period_s
        events = self.plant.step(self._held, t_end)
        self._cycle += 1
        self._reading = None
        self._truth = None
        if any(self._held_saturated):   # the notes only when a joint is clipped (the common period has none)
            saturated = tuple(n for n, s in zip(ACTUATED_JOINTS, self._held_saturated) if s)
            self.counters.saturated += len(saturated)
            events = events + tuple(PlantEvent(SATURATED, t_end - self.config.period_s, joint=n) for n in saturated)
        else:
            saturated = ()
        self._last_events = events
        return StepReport(self._cycle, self.time_s, events, saturated, self.plant.force_values())

    def joint_truth(self) -> tuple:
        """(q, v, applied_effort) of the ground truth at the current sample, the same tuples as
        ``truth()``'s, without the rest of it (the energies need a mass matrix): what the
        /rabbit/sim/joint_states observer needs every cycle."""
        t = self._truth
        if t is not None:
            return t.q, t.v, t.applied_effort
        p = self.plant
        return tuple(p.q.tolist()), tuple(p.v.tolist()), tuple(p.joint_effort().tolist())

    def truth(self) -> Truth:
        """Ground truth at the current sample (computed once per cycle)."""
        if self._truth is None:
            p = self.plant
            ke, pe = p.energies()
            f = p.forces
            if p.ground is None:
                modes = (p.mode.feet[0].value, p.mode.feet[1].value)
            else:
                modes = tuple("ground" if c else "free" for c in p.in_contact)
            self._truth = Truth(
                cycle=self._cycle, time_s=self.time_s, q=tuple(p.q.tolist()), v=tuple(p.v.tolist()),
                motor_effort=tuple(p.motor_effort.tolist()), applied_effort=tuple(p.joint_effort().tolist()),
                in_contact=p.in_contact, normal_force=(float(f[0, 1]), float(f[1, 1])),
                tangential_force=(float(f[0, 0]), float(f[1, 0])), kinetic_energy=ke, potential_energy=pe,
                contact_modes=modes, fallen=p.fallen,  # type: ignore[arg-type]
                events=tuple(str(e) for e in self._last_events))
        return self._truth
