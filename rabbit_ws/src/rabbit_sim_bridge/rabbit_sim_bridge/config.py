"""Everything the sim bridge can be told, as declared settings (rclpy-free).

The bridge's parameters are exactly the fields of these classes (plus every node's
common ones, rabbit_runtime.common): :data:`SIM_BRIDGE` is its spec, which the node
declares and `rabbit walk --set sim_bridge.NAME=VALUE` is checked against.

- :class:`BridgeConfig` -- pacing (lockstep / real time), start, pushes, status, the
  initial state;
- :class:`PlantModelConfig` -- the plant's model, perturbed from the parameter file
  (robustness studies: the controller keeps the nominal model);
- rabbit_sim_bridge.plant.PlantConfig -- ground, integration, actuators, falls;
- rabbit_sim_bridge.io.SensorConfig -- contact-switch bounce and thresholds, and (inherited from
  rabbit_sim_bridge.io.faults) SensorFaultConfig -- bias, drift, noise, stuck switch, lost /
  duplicated samples, lost encoder counts -- and DisturbanceConfig -- pushes at a step and
  phase, a start off the initial state. They travel in the SensorConfig the node hands the
  Simulator; they are listed here as SensorConfig's parameters (flat, unique names).

Every perturbation applies to the plant and its sensors only; the controller keeps the
nominal model. Ground model, friction coefficient, torque limit and gear friction on/off are
PlantConfig's ``ground``, ``friction_coefficient``, ``torque_limit_nm``, ``joint_friction``.
:func:`perturbations` says compactly what a set of configs applies (study rows, summaries).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from rabbit_runtime import topics
from rabbit_runtime.common import node_spec
from rabbit_runtime.settings import setting, validate_config
from rabbit_sim_bridge.io.sensors import SensorConfig
from rabbit_sim_bridge.pacing import WAIT_MONITOR, WAIT_RECORDER
from rabbit_sim_bridge.plant.config import PlantConfig

CONTACT_SETS = {"both": (True, True), "left": (True, False), "right": (False, True), "none": (False, False)}
CONTACT_NAMES = {v: k for k, v in CONTACT_SETS.items()}
# The largest push the bridge takes, scheduled or on /rabbit/sim/push: |F_x|, |F_z| [N], duration [s].
PUSH_LIMITS = (2000.0, 10.0)
LINKS5 = ("torso", "left_femur", "right_femur", "left_tibia", "right_tibia")


@dataclass(frozen=True)
class FlowControlled:
    """An observer a lockstep bridge waits for: it publishes its progress (std_msgs/UInt64, samples
    handled) on ``topic``; the bridge's parameter ``window_parameter`` [cycles] is how far behind it
    may fall (0 = not waited for)."""

    name: str                 # rabbit_sim_bridge.pacing.WAIT_*: what a stall on it waits for
    topic: str
    window_parameter: str
    who: str                  # in words, for the stall report
    handled: str              # what its progress counts, in words


# Every observer that can hold the lockstep loop, in the order a stall names them.
FLOW_CONTROLLED = (
    FlowControlled(WAIT_RECORDER, topics.RECORDER_PROGRESS, "recorder_window_cycles", "the recorder", "written"),
    FlowControlled(WAIT_MONITOR, topics.MONITOR_PROGRESS, "monitor_window_cycles", "the walk monitor", "consumed"),
)


@dataclass(frozen=True)
class BridgeConfig:
    """Pacing, start, pushes, status and the initial state of the bridge."""

    seed: int = setting(0, "1", "seed of the switch-bounce random numbers", lo=0, hi=2**31 - 1, integer=True)
    initial_q: Optional[tuple] = setting(
        None, "m, m, rad x5", "initial coordinates (base_x, base_z, base_pitch, left_hip, left_knee, right_hip, "
        "right_knee); unset = the simulator's standing default", optional=True, length=7, lo=-1e6, hi=1e6,
        kind="float[]")
    initial_v: Optional[tuple] = setting(None, "m/s, rad/s", "initial rates of the seven coordinates; unset = at rest",
                                         optional=True, length=7, lo=-1e3, hi=1e3, kind="float[]")
    initial_contact: str = setting("both", "-", "feet on the ground at start", choices=tuple(CONTACT_SETS))
    push_at_s: Optional[float] = setting(None, "s", "sim time of a scheduled hip push; unset = none "
                                         "(deterministic in lockstep)", lo=0.0, hi=1e6, optional=True, kind="float")
    push_force_x_n: float = setting(0.0, "N", "scheduled push, forward component", lo=-PUSH_LIMITS[0], hi=PUSH_LIMITS[0])
    push_force_z_n: float = setting(0.0, "N", "scheduled push, vertical component", lo=-PUSH_LIMITS[0], hi=PUSH_LIMITS[0])
    push_duration_s: float = setting(0.0, "s", "scheduled push duration", lo=0.0, hi=PUSH_LIMITS[1])
    republish_period_s: float = setting(0.1, "s", "lockstep: re-publish the waiting sample after this much wall time",
                                        lo=0.005, hi=10.0)
    status_period_cycles: int = setting(667, "cycles", "cycles between /rabbit/sim/status messages", lo=1, hi=10**7,
                                        integer=True)
    max_cycles: int = setting(0, "cycles", "stop stepping after this many cycles; 0 = never", lo=0, hi=2**62,
                              integer=True)
    wait_for_start: bool = setting(False, "bool", "do not publish sample 0 before a message on /rabbit/sim/start "
                                   "(std_msgs/Empty), so a monitor or recorder can subscribe to everything first")
    start_delay_s: float = setting(0.0, "s", "wall time to wait after the start signal", lo=0.0, hi=60.0)
    final_status_file: Optional[str] = setting(None, "-", "on exit, write the final counters (JSON) here: what was "
                                               "published; unset = nowhere", optional=True, kind="str")
    late_commands: str = setting("hold", "-", "realtime: a late command is held from the next tick on (hold: the "
                                 "newest value wins, as a DAC) or never applied (drop)", choices=("hold", "drop"))
    spin_margin_s: float = setting(0.0003, "s", "realtime: stop blocking in the executor this long before a tick "
                                   "and poll until it", lo=0.0, hi=0.0015)
    command_poll_s: float = setting(0.0, "s", "realtime: after publishing a sample, poll the executor (instead of "
                                    "blocking) until this long after it, until the command answering it is in; 0 = off",
                                    lo=0.0, hi=0.0015)
    command_poll_from_s: float = setting(0.0, "s", "realtime: the poll for the command (command_poll_s) begins this "
                                         "long after the sample (before: a blocking wait)", lo=0.0, hi=0.0015)
    recorder_window_cycles: int = setting(0, "cycles", "lockstep flow control: hold sample k while the recorder "
                                          "(/rabbit/recorder/progress) is more than this many samples behind; 0 = off",
                                          lo=0, hi=100000, integer=True)
    monitor_window_cycles: int = setting(0, "cycles", "lockstep flow control: hold sample k while the walk monitor "
                                         "of rabbit walk (/rabbit/monitor/progress) is more than this many samples "
                                         "behind; 0 = off (rabbit walk sets it in lockstep)", lo=0, hi=100000,
                                         integer=True)
    watchdog_cycles: int = setting(5, "cycles", "realtime watchdog: after this many consecutive ticks without a "
                                   "usable command (none on time, no late one to hold), the periods get the safe "
                                   "torque (watchdog_torque) until a command is applied again; 0 = off",
                                   lo=0, hi=10**6, integer=True)
    watchdog_torque: str = setting("damping", "-", "realtime watchdog's safe torque: damping (u = -K qdot on the "
                                   "four joints, K = watchdog_damping_nms_rad, qdot the plant's joint rates, "
                                   "saturated at the torque limit) or zero", choices=("damping", "zero"))
    watchdog_damping_nms_rad: float = setting(20.0, "N m s/rad", "realtime watchdog: K of the damping safe torque "
                                              "(the controller's safe command uses 20)", lo=0.0, hi=1e3)
    stall_timeout_s: float = setting(10.0, "s", "lockstep: report a stall (status, /diagnostics, log, final "
                                     "counters) when one input -- the command answering the current sample, or the "
                                     "progress of an observer holding it (recorder, walk monitor) -- is awaited "
                                     "longer than this wall time; 0 = never",
                                     lo=0.0, hi=1e6)

    def __post_init__(self) -> None:
        validate_config(self)


@dataclass(frozen=True)
class PlantModelConfig:
    """The plant's model: the bridge's parameter file, perturbed (the controller keeps its own model)."""

    plant_mass_scale: float = setting(1.0, "1", "every link mass of the plant scaled by this (robustness studies)",
                                      lo=0.1, hi=10.0)
    plant_inertia_scale: float = setting(1.0, "1", "every link inertia of the plant scaled by this", lo=0.1, hi=10.0)
    plant_torso_extra_mass_kg: float = setting(0.0, "kg", "a load on the torso at its CoM (seed: +10 kg)",
                                               lo=0.0, hi=100.0)
    # per link and per leg (multiplying the global scales above)
    plant_mass_scale_torso: float = setting(1.0, "1", "plant torso: mass x this (x plant_mass_scale)",
                                            lo=0.1, hi=10.0)
    plant_mass_scale_left_femur: float = setting(1.0, "1", "plant left femur: mass x this (x plant_mass_scale)",
                                                 lo=0.1, hi=10.0)
    plant_mass_scale_right_femur: float = setting(1.0, "1", "plant right femur: mass x this (x plant_mass_scale)",
                                                  lo=0.1, hi=10.0)
    plant_mass_scale_left_tibia: float = setting(1.0, "1", "plant left tibia: mass x this (x plant_mass_scale)",
                                                 lo=0.1, hi=10.0)
    plant_mass_scale_right_tibia: float = setting(1.0, "1", "plant right tibia: mass x this (x plant_mass_scale)",
                                                  lo=0.1, hi=10.0)
    plant_inertia_scale_torso: float = setting(1.0, "1", "plant torso: inertia x this (x plant_inertia_scale)",
                                               lo=0.1, hi=10.0)
    plant_inertia_scale_left_femur: float = setting(1.0, "1", "plant left femur: inertia x this (x plant_inertia_scale)",
                                                    lo=0.1, hi=10.0)
    plant_inertia_scale_right_femur: float = setting(1.0, "1", "plant right femur: inertia x this (x plant_inertia_scale)",
                                                     lo=0.1, hi=10.0)
    plant_inertia_scale_left_tibia: float = setting(1.0, "1", "plant left tibia: inertia x this (x plant_inertia_scale)",
                                                    lo=0.1, hi=10.0)
    plant_inertia_scale_right_tibia: float = setting(1.0, "1", "plant right tibia: inertia x this (x plant_inertia_scale)",
                                                     lo=0.1, hi=10.0)
    plant_com_scale_torso: float = setting(1.0, "1", "plant torso: CoM offset x this",
                                           lo=0.1, hi=3.0)
    plant_com_scale_left_femur: float = setting(1.0, "1", "plant left femur: CoM offset x this",
                                                lo=0.1, hi=3.0)
    plant_com_scale_right_femur: float = setting(1.0, "1", "plant right femur: CoM offset x this",
                                                 lo=0.1, hi=3.0)
    plant_com_scale_left_tibia: float = setting(1.0, "1", "plant left tibia: CoM offset x this",
                                                lo=0.1, hi=3.0)
    plant_com_scale_right_tibia: float = setting(1.0, "1", "plant right tibia: CoM offset x this",
                                                 lo=0.1, hi=3.0)
    plant_point_mass_kg: float = setting(0.0, "kg", "a point mass added to the plant on plant_point_mass_link",
                                         lo=0.0, hi=100.0)
    plant_point_mass_link: str = setting("torso", "-", "the link carrying the point mass", choices=LINKS5)
    plant_point_mass_at_m: float = setting(0.0, "m", "where: distance from the link's proximal joint along it "
                                           "(torso: above the hip; femur from the hip, tibia from the knee)",
                                           lo=0.0, hi=1.0)
    plant_friction_scale: float = setting(1.0, "1", "the plant's gear friction (viscous and Coulomb, IJRR Table 1) "
                                          "scaled by this (joint_friction switches it off altogether)", lo=0.0, hi=10.0)
    plant_ground_height_m: float = setting(0.0, "m", "the floor this far above the boom's reference floor (the boom's "
                                           "pivot is this much lower relative to the walking surface: the measured hip "
                                           "height reads this much high)", lo=-0.3, hi=0.3)

    def __post_init__(self) -> None:
        validate_config(self)

    def apply(self, params):
        """The plant's RabbitParameters: ``params`` perturbed (the same object when nothing is)."""
        if self == PlantModelConfig():
            return params
        links = ("torso", "femur", "tibia")
        mass = {n: self.plant_mass_scale for n in links}
        inertia = {n: self.plant_inertia_scale for n in links}
        com = {}
        for n in LINKS5:
            mass[n] = mass.get(n, 1.0) * getattr(self, f"plant_mass_scale_{n}")
            inertia[n] = inertia.get(n, 1.0) * getattr(self, f"plant_inertia_scale_{n}")
            com[n] = getattr(self, f"plant_com_scale_{n}")
        points = ((self.plant_point_mass_link, self.plant_point_mass_kg, self.plant_point_mass_at_m),) \
            if self.plant_point_mass_kg else ()
        return params.perturbed(mass_scale=mass, inertia_scale=inertia, com_scale=com, point_masses=points,
                                torso_extra_mass_kg=self.plant_torso_extra_mass_kg,
                                friction_scale=self.plant_friction_scale,
                                boom_pivot_shift_m=-self.plant_ground_height_m)

    def applied(self) -> dict:
        """The non-default fields (what the plant's model differs by), compactly."""
        from dataclasses import fields
        return {f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) != f.default}


def perturbations(plant_model: "PlantModelConfig", plant: PlantConfig, sensors: SensorConfig,
                  bridge: Optional[BridgeConfig] = None) -> dict:
    """Everything applied to the plant and its sensors that differs from the defaults, flat."""
    from dataclasses import fields
    from rabbit_sim_bridge.io.faults import applied
    out = dict(plant_model.applied())
    for name in ("ground", "friction_coefficient", "torque_limit_nm", "joint_friction"):
        v = getattr(plant, name)
        if v != next(f.default for f in fields(PlantConfig) if f.name == name):
            out[name] = v
    for f in fields(SensorConfig):
        if f.name in ("bounce_s", "chatter_probability") and getattr(sensors, f.name) != f.default:
            out[f.name] = getattr(sensors, f.name)
    out.update(applied(sensors))
    if bridge is not None and bridge.push_at_s is not None:
        out.update(push_at_s=bridge.push_at_s, push_force_x_n=bridge.push_force_x_n,
                   push_duration_s=bridge.push_duration_s)
    return out


SIM_BRIDGE = node_spec("sim_bridge", BridgeConfig, PlantModelConfig, PlantConfig, SensorConfig)
