"""The encoder driver core: one RawSensors sample in, measured joint states and
debounced contacts out (seed Fig. 15, "sensors"; topics /rabbit/joint_states and
/rabbit/contacts).

Choices:
- Position source: the absolute joint encoders (8192 counts/rev on the gear output,
  0.77 mrad a count) by default. The motor encoders (250 counts/rev x 50 gear = 12500
  counts per joint revolution, 0.50 mrad) are incremental, counted from power-on: the
  driver aligns them to the joint encoders on the first sample and thereafter uses them
  as a cross-check (|motor - joint| > ``motor_mismatch_tolerance_rad`` flags the joint:
  belt slip, a lost count, compliance -- the seed's reason for having both) or, with
  ``position_source = "motor"``, as the higher-resolution position. The gain (x1.5
  resolution) is small and an incremental count can be lost; hence the default.
- Velocity: the least-squares slope of the last ``velocity_window_samples`` positions
  (:mod:`rabbit_control.driver.velocity`), delay (window - 1)/2 cycles (3 cycles =
  4.5 ms by default); NaN (and ``velocity_valid`` false) until ``velocity_min_samples``
  samples are in the window.
- Contacts: :mod:`rabbit_control.driver.debounce`.
- Cycles: a sample whose cycle is not after the last accepted one is rejected
  (:class:`InputError`); a jump of more than one cycle is a *gap*: it is counted, the
  velocity fit restarts from the new sample and partly counted switch changes are
  forgotten. Malformed or non-finite inputs are rejected with an error naming the field
  and the cycle; a rejected sample leaves the driver's state unchanged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from rabbit_runtime.settings import setting, validate_config
from rabbit_control.driver.debounce import ContactDebouncer
from rabbit_control.driver.encoders import EncoderScales, wrap_angle
from rabbit_control.driver.velocity import FixedLagSlope
from rabbit_control.errors import InputError
from rabbit_description.errors import ParameterError
from rabbit_description.parameters import RabbitParameters
from rabbit_description.urdf import JOINT_NAMES


@dataclass(frozen=True)
class EncoderDriverConfig:
    joint_offsets_rad: tuple = setting((0.0, 0.0, 0.0, 0.0), "rad",
                                       "calibration offsets of the joint encoders (left_hip, left_knee, right_hip, right_knee), added to counts x 2 pi/cpr",
                                       lo=-math.pi, hi=math.pi, length=4)
    torso_offset_rad: float = setting(0.0, "rad", "calibration offset of the torso encoder", lo=-math.pi, hi=math.pi)
    boom_surge_offset_rad: float = setting(0.0, "rad", "calibration offset of the boom surge encoder", lo=-math.pi, hi=math.pi)
    boom_pitch_offset_rad: float = setting(0.0, "rad", "calibration offset of the boom pitch encoder", lo=-math.pi / 2, hi=math.pi / 2)
    boom_x_offset_m: float = setting(0.0, "m", "distance reported at zero surge counts", lo=-1e6, hi=1e6)
    position_source: str = setting("joint", "-", "joint angles from the absolute joint encoders or the aligned motor encoders",
                                   choices=("joint", "motor"))
    motor_mismatch_tolerance_rad: float = setting(0.01, "rad", "motor vs joint encoder disagreement flagged as a mismatch",
                                                  lo=1e-4, hi=1.0)
    velocity_window_samples: int = setting(7, "samples", "samples in the least-squares velocity fit (delay (n-1)/2 cycles)",
                                           lo=2, hi=64, integer=True)
    velocity_min_samples: int = setting(3, "samples", "samples needed after a start or gap before velocities are reported",
                                        lo=2, hi=64, integer=True)
    debounce_close_samples: int = setting(3, "samples", "consecutive closed readings that accept a contact", lo=1, hi=200, integer=True)
    debounce_open_samples: int = setting(3, "samples", "consecutive open readings that accept a lift-off", lo=1, hi=200, integer=True)

    def __post_init__(self) -> None:
        validate_config(self)
        if self.velocity_min_samples > self.velocity_window_samples:
            raise ParameterError(f"EncoderDriverConfig.velocity_min_samples ({self.velocity_min_samples}) must not exceed "
                             f"velocity_window_samples ({self.velocity_window_samples})")


@dataclass(frozen=True)
class DriverOutput:
    """One sample's measured state; maps onto sensor_msgs/JointState and rabbit_msgs/ContactState."""

    cycle: int
    t_s: float
    position: np.ndarray          # (7,) JOINT_NAMES order [m, m, rad x 5]; base_x, base_z from the boom
    velocity: np.ndarray          # (7,) [m/s, rad/s]; NaN while the fit has too few samples
    velocity_valid: bool
    velocity_delay_s: float       # delay of this velocity estimate [s]
    motor_position: np.ndarray    # (4,) joint angles from the aligned motor encoders [rad]
    encoder_mismatch: tuple       # (4,) bool: |motor - joint| above tolerance
    raw_contact: tuple            # (left, right) switch as read
    contact: tuple                # debounced
    bounces: tuple                # (left, right) rejected switch changes since start
    gap: bool                     # this sample came after missing cycles (filters restarted)
    gaps: int                     # gaps since start
    missed_cycles: int            # cycles missing in those gaps
    rejected: int                 # samples rejected since start

    names: tuple = JOINT_NAMES


def _int_array(x, n: int, field: str, cycle: int) -> np.ndarray:
    a = np.asarray(x)
    if a.shape != (n,) or a.dtype.kind not in "iu":
        raise InputError(f"RawSensors.{field} (cycle {cycle}): expected {n} integer counts, got {x!r}")
    return a


def _int_scalar(x, field: str, cycle: int) -> int:
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, np.integer)):
        raise InputError(f"RawSensors.{field} (cycle {cycle}): expected an integer count, got {x!r}")
    return int(x)


class EncoderDriver:
    """RawSensors counts -> angles, distances, velocities and debounced contacts."""

    def __init__(self, params: RabbitParameters, config: Optional[EncoderDriverConfig] = None) -> None:
        self.params = params
        self.config = config if config is not None else EncoderDriverConfig()
        self.scales = EncoderScales.from_parameters(params)
        c = self.config
        self._offsets = np.asarray(c.joint_offsets_rad, dtype=float)
        self._slope = FixedLagSlope(7, c.velocity_window_samples, c.velocity_min_samples, params.sample_period_s)
        self._debounce = ContactDebouncer(c.debounce_close_samples, c.debounce_open_samples)
        self._motor_zero: Optional[np.ndarray] = None
        self._last_cycle: Optional[int] = None
        self.gaps = 0
        self.missed_cycles = 0
        self.rejected = 0

    @property
    def velocity_delay_cycles(self) -> float:
        """Delay of the (full-window) velocity estimate [cycles]."""
        return FixedLagSlope.delay_cycles(self.config.velocity_window_samples)

    def step(self, t_s: float, cycle: int, *, joint_counts: Sequence[int], motor_counts: Sequence[int],
             torso_counts: int, boom_surge_counts: int, boom_pitch_counts: int,
             contact: Sequence[bool]) -> DriverOutput:
        """Decode the RawSensors sample ``cycle`` taken at ``t_s`` [s].

        Raises:
            InputError: a field is malformed (wrong length, not integer counts), ``t_s`` is
                not finite, or ``cycle`` is not after the last accepted cycle. The sample is
                counted in ``rejected`` and does not change the driver's state.
        """
        try:
            return self._step(t_s, cycle, joint_counts, motor_counts, torso_counts, boom_surge_counts,
                              boom_pitch_counts, contact)
        except InputError:
            self.rejected += 1
            raise

    def _check_cycle(self, t_s: float, cycle) -> bool:
        """True when ``cycle`` follows a gap."""
        if isinstance(cycle, (bool, np.bool_)) or not isinstance(cycle, (int, np.integer)) or cycle < 0:
            raise InputError(f"RawSensors.cycle must be a non-negative integer, got {cycle!r}")
        if not isinstance(t_s, (int, float, np.floating)) or not math.isfinite(t_s):
            raise InputError(f"RawSensors (cycle {cycle}): sample time must be finite, got {t_s!r}")
        if self._last_cycle is not None and cycle <= self._last_cycle:
            raise InputError(f"RawSensors (cycle {cycle}): not after the last accepted cycle {self._last_cycle} "
                             f"(duplicate or out of order); sample dropped")
        return self._last_cycle is not None and cycle > self._last_cycle + 1

    def _step(self, t_s, cycle, joint_counts, motor_counts, torso_counts, boom_surge_counts, boom_pitch_counts,
              contact) -> DriverOutput:
        gap = self._check_cycle(t_s, cycle)
        jc = _int_array(joint_counts, 4, "joint_counts", cycle)
        mc = _int_array(motor_counts, 4, "motor_counts", cycle)
        tc = _int_scalar(torso_counts, "torso_counts", cycle)
        sc = _int_scalar(boom_surge_counts, "boom_surge_counts", cycle)
        pc = _int_scalar(boom_pitch_counts, "boom_pitch_counts", cycle)
        if len(contact) != 2 or not all(isinstance(b, (bool, np.bool_)) for b in contact):
            raise InputError(f"RawSensors.contact (cycle {cycle}): expected two booleans, got {contact!r}")
        # ---- accepted: update the state ----
        c, sc_ = self.config, self.scales
        joints = sc_.joint_angles(jc, self._offsets)
        if self._motor_zero is None:
            self._motor_zero = joints - mc * sc_.motor_rad_per_count
        motor = self._motor_zero + mc * sc_.motor_rad_per_count
        mismatch = tuple(bool(x) for x in np.abs(wrap_angle(motor - joints)) > c.motor_mismatch_tolerance_rad)
        pos = np.empty(7)
        pos[0] = sc_.boom_distance(sc, c.boom_surge_offset_rad, c.boom_x_offset_m)
        pos[1] = sc_.boom_hip_height(pc, c.boom_pitch_offset_rad)
        pos[2] = sc_.torso_pitch(tc, c.torso_offset_rad)
        pos[3:] = motor if c.position_source == "motor" else joints
        if gap:
            self.gaps += 1
            self.missed_cycles += int(cycle - self._last_cycle - 1)
            self._slope.reset()
            self._debounce.reset_pending()
        vel = self._slope.push(pos)
        raw = (bool(contact[0]), bool(contact[1]))
        deb = self._debounce.update(raw)
        self._last_cycle = int(cycle)
        pos.flags.writeable = False
        vel.flags.writeable = False
        motor.flags.writeable = False
        return DriverOutput(cycle=int(cycle), t_s=float(t_s), position=pos, velocity=vel,
                            velocity_valid=self._slope.samples >= c.velocity_min_samples,
                            velocity_delay_s=self._slope.delay_s(), motor_position=motor,
                            encoder_mismatch=mismatch, raw_contact=raw, contact=deb,
                            bounces=(self._debounce.bounces[0], self._debounce.bounces[1]), gap=gap,
                            gaps=self.gaps, missed_cycles=self.missed_cycles, rejected=self.rejected)
