"""Everything the sim bridge can be told, as declared settings (rclpy-free).

The bridge's parameters are exactly the fields of these classes (plus every node's
common ones, rabbit_runtime.common): :data:`SIM_BRIDGE` is its spec, which the node
declares and `rabbit walk --set sim_bridge.NAME=VALUE` is checked against.

- :class:`BridgeConfig` -- pacing (lockstep / real time), start, pushes, status, the
  initial state;
- :class:`PlantModelConfig` -- the plant's model, perturbed from the parameter file
  (robustness studies: the controller keeps the nominal model);
- rabbit_sim_bridge.plant.PlantConfig -- ground, integration, actuators, falls;
- rabbit_sim_bridge.io.SensorConfig -- contact-switch bounce and thresholds.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from rabbit_runtime.common import node_spec
from rabbit_runtime.settings import setting, validate_config
from rabbit_sim_bridge.io.sensors import SensorConfig
from rabbit_sim_bridge.plant.config import PlantConfig

CONTACT_SETS = {"both": (True, True), "left": (True, False), "right": (False, True), "none": (False, False)}
CONTACT_NAMES = {v: k for k, v in CONTACT_SETS.items()}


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
    push_force_x_n: float = setting(0.0, "N", "scheduled push, forward component", lo=-2000.0, hi=2000.0)
    push_force_z_n: float = setting(0.0, "N", "scheduled push, vertical component", lo=-2000.0, hi=2000.0)
    push_duration_s: float = setting(0.0, "s", "scheduled push duration", lo=0.0, hi=10.0)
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
    recorder_window_cycles: int = setting(0, "cycles", "lockstep flow control: hold sample k while the recorder "
                                          "(/rabbit/recorder/progress) is more than this many samples behind; 0 = off",
                                          lo=0, hi=100000, integer=True)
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
                                     "recorder's progress -- is awaited longer than this wall time; 0 = never",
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

    def __post_init__(self) -> None:
        validate_config(self)

    def apply(self, params):
        """The plant's RabbitParameters: ``params`` perturbed (the same object when nothing is)."""
        if self.plant_mass_scale == 1.0 and self.plant_inertia_scale == 1.0 and not self.plant_torso_extra_mass_kg:
            return params
        links = ("torso", "femur", "tibia")
        return params.perturbed(mass_scale={n: self.plant_mass_scale for n in links},
                                inertia_scale={n: self.plant_inertia_scale for n in links},
                                torso_extra_mass_kg=self.plant_torso_extra_mass_kg)


SIM_BRIDGE = node_spec("sim_bridge", BridgeConfig, PlantModelConfig, PlantConfig, SensorConfig)
