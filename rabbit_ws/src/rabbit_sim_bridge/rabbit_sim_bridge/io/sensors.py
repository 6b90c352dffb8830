"""What RABBIT's dSPACE board reads each 1.5 ms sample (rabbit_msgs/RawSensors)."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from rabbit_description.model import ACTUATED, IPITCH, IX, IZ
from rabbit_description.parameters import RabbitParameters
from rabbit_sim_bridge.io.encoders import (absolute_counts, boom_pitch_angle_rad, boom_surge_angle_rad,
                                           incremental_counts)
from rabbit_sim_bridge.io.faults import DisturbanceConfig, SensorFaultConfig, stuck_switch
from rabbit_sim_bridge.io.switches import ContactSwitches
from rabbit_runtime.settings import setting
from rabbit_sim_bridge.plant.errors import ConfigError


@dataclass(frozen=True)
class SensorConfig(SensorFaultConfig, DisturbanceConfig):
    """Sensor emulation settings (resolutions come from the parameter file's sensors section).

    It inherits the fault and disturbance settings (io/faults.py): the bridge node builds this
    class and hands it to the Simulator, so they are the bridge's parameters too.
    """

    bounce_s: float = setting(0.0, "s", "contact-switch chatter after each contact change; 0 = off", lo=0.0, hi=1.0)
    chatter_probability: float = setting(0.5, "1", "during the bounce, chance a sample reads the previous state",
                                         lo=0.0, hi=1.0)
    switch_force_threshold_n: float = setting(0.0, "N", "compliant ground: a switch closes above this normal force",
                                              lo=0.0, hi=1e4)

    def __post_init__(self) -> None:
        DisturbanceConfig.__post_init__(self)   # validate_config of every declared field + the pushes
        for name in ("bounce_s", "chatter_probability", "switch_force_threshold_n"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ConfigError(f"SensorConfig.{name}: must be a finite number >= 0, got {value!r}")
        if self.chatter_probability > 1:
            raise ConfigError(f"SensorConfig.chatter_probability: must be in [0, 1], got {self.chatter_probability!r}")


@dataclass(frozen=True)
class RawReading:
    """One sample of raw sensor values; the fields of rabbit_msgs/RawSensors."""

    cycle: int
    time_s: float                                 # sample time k * period [s]
    joint_counts: tuple[int, int, int, int]       # absolute joint encoders (left_hip, left_knee, right_hip, right_knee)
    motor_counts: tuple[int, int, int, int]       # incremental motor-shaft encoders, from reset
    torso_counts: int                             # torso angle w.r.t. the vertical, + = leaning forward
    boom_surge_counts: int                        # bar yaw, from reset (distance = angle * boom_radius_m)
    boom_pitch_counts: int                        # bar elevation (hip height = pivot + radius sin(angle))
    contact: tuple[bool, bool]                    # contact switches (left, right), True = closed


class SensorSuite:
    """Encoders and contact switches of one robot, reset with the plant."""

    def __init__(self, params: RabbitParameters, config: SensorConfig, *, seed: int) -> None:
        self.params = params
        self.config = config
        self.switches = ContactSwitches(bounce_s=config.bounce_s, chatter_probability=config.chatter_probability,
                                        seed=seed)
        self._motor_ref = np.zeros(4)
        self._surge_ref = 0.0
        self._faulty = config.any_fault
        if self._faulty:
            self._lost = set(int(c) for c in config.fault_lost_sample_cycles)
            self._dup = set(int(c) for c in config.fault_duplicate_sample_cycles)
            self._stuck = stuck_switch(config.fault_switch)
            self._lost_joint = ("left_hip", "left_knee", "right_hip", "right_knee").index(
                config.fault_lost_count_joint) if config.fault_lost_count_joint != "none" else -1

    def reset(self, q: np.ndarray, contact: tuple[bool, bool], t_s: float) -> None:
        """Power-on at state ``q``: the incremental counters start from here."""
        self._motor_ref = self.params.gear_ratio * np.asarray(q, dtype=float)[list(ACTUATED)]
        self._surge_ref = boom_surge_angle_rad(float(q[IX]), self.params.boom_radius_m)
        self.switches.reset(contact, t_s)
        if self._faulty:
            self._noise_rng = np.random.default_rng(self.config.fault_seed)
            self._previous: RawReading | None = None   # the last sample's true reading
            self._delayed: RawReading | None = None    # a duplicated sample's own reading, delivered next

    def read(self, cycle: int, t_s: float, q: np.ndarray, contact: tuple[bool, bool]) -> RawReading:
        """Quantise the true configuration ``q`` (7,) and contact state into a RawReading."""
        if self._faulty:
            return self._read_faulty(cycle, t_s, q, contact)
        return self._read(cycle, t_s, q, contact)

    def _read_faulty(self, cycle: int, t_s: float, q: np.ndarray, contact: tuple[bool, bool]) -> RawReading:
        """The reading with the configured sensor faults (SensorFaultConfig)."""
        c = self.config
        err = np.asarray(c.fault_bias_rad, dtype=float) + np.asarray(c.fault_drift_rad_s, dtype=float) * float(t_s)
        if any(c.fault_noise_rad):
            err = err + self._noise_rng.standard_normal(5) * np.asarray(c.fault_noise_rad, dtype=float)
        qm = np.array(q, dtype=float)
        qm[IPITCH] += err[0]
        for n, i in enumerate(ACTUATED):
            qm[i] += err[1 + n]
        r = self._read(cycle, t_s, qm, contact)
        if self._stuck is not None and t_s >= c.fault_switch_from_s:
            leg, closed = self._stuck
            sw = list(r.contact)
            sw[leg] = closed
            r = dataclasses.replace(r, contact=(sw[0], sw[1]))
        if self._lost_joint >= 0 and t_s >= c.fault_lost_count_at_s:
            mc = list(r.motor_counts)
            mc[self._lost_joint] -= int(c.fault_lost_counts)
            r = dataclasses.replace(r, motor_counts=tuple(mc))
        true_r, previous = r, self._previous
        self._previous = true_r
        if self._delayed is not None:          # the sample after a duplicate: one sample late
            r, self._delayed = self._delayed, None
        elif previous is not None and (cycle in self._dup):
            r, self._delayed = previous, true_r
        elif previous is not None and (cycle in self._lost or (c.fault_lost_sample_every
                                                               and cycle % c.fault_lost_sample_every == 0)):
            r = previous
        else:
            return r
        return dataclasses.replace(r, cycle=int(cycle), time_s=float(t_s))

    def _read(self, cycle: int, t_s: float, q: np.ndarray, contact: tuple[bool, bool]) -> RawReading:
        p = self.params
        joints = [float(q[i]) for i in ACTUATED]
        motor = [p.gear_ratio * a for a in joints]
        return RawReading(
            cycle=int(cycle),
            time_s=float(t_s),
            joint_counts=tuple(absolute_counts(a, p.joint_encoder_counts_per_rev)  # type: ignore[arg-type]
                               for a in joints),
            motor_counts=tuple(incremental_counts(m, r, p.motor_encoder_counts_per_rev)  # type: ignore[arg-type]
                               for m, r in zip(motor, self._motor_ref.tolist())),
            torso_counts=absolute_counts(float(q[IPITCH]), p.torso_encoder_counts_per_rev),
            boom_surge_counts=incremental_counts(boom_surge_angle_rad(float(q[IX]), p.boom_radius_m),
                                                 self._surge_ref, p.boom_encoder_counts_per_rev),
            boom_pitch_counts=absolute_counts(boom_pitch_angle_rad(float(q[IZ]), p.boom_pivot_height_m,
                                                                   p.boom_radius_m), p.boom_encoder_counts_per_rev),
            contact=self.switches.read(contact, t_s),
        )
