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
  ``position_source = "motor"``, as the higher-resolution position. A disagreement above
  ``encoder_fault_tolerance_rad`` for ``encoder_fault_persistence_samples`` samples is a
  *sensor fault* named by joint (``EncoderDriver.faults``: supervision.faults.SensorFault;
  reaction: flag, the node puts it on /diagnostics). The gain (x1.5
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
from rabbit_control.driver.encoders import EncoderScales
from rabbit_control.driver.velocity import FixedLagSlope
from rabbit_control.errors import InputError
from rabbit_control.supervision.faults import MotorJointCheck
from rabbit_description.errors import ParameterError
from rabbit_description.parameters import RabbitParameters
from rabbit_description.urdf import JOINT_NAMES


@dataclass(frozen=True)
class EncoderDriverConfig:
    joint_offsets_rad: tuple = setting((0.0, 0.0, 0.0, 0.0), "rad",
                                       "calibration offsets of the joint encoders (left_hip, left_knee, right_hip, "
                                       "right_knee), added to counts x 2 pi/cpr",
                                       lo=-math.pi, hi=math.pi, length=4)
    torso_offset_rad: float = setting(0.0, "rad", "calibration offset of the torso encoder", lo=-math.pi, hi=math.pi)
    boom_surge_offset_rad: float = setting(0.0, "rad", "calibration offset of the boom surge encoder", lo=-math.pi, hi=math.pi)
    boom_pitch_offset_rad: float = setting(0.0, "rad", "calibration offset of the boom pitch encoder",
                                           lo=-math.pi / 2, hi=math.pi / 2)
    boom_x_offset_m: float = setting(0.0, "m", "distance reported at zero surge counts", lo=-1e6, hi=1e6)
    position_source: str = setting("joint", "-", "joint angles from the absolute joint encoders or the aligned motor encoders",
                                   choices=("joint", "motor"))
    motor_mismatch_tolerance_rad: float = setting(0.01, "rad", "motor vs joint encoder disagreement flagged as a mismatch",
                                                  lo=1e-4, hi=1.0)
    velocity_window_samples: int = setting(7, "samples", "samples in the least-squares velocity fit (delay (n-1)/2 cycles)",
                                           lo=2, hi=64, integer=True)
    velocity_min_samples: int = setting(3, "samples", "samples needed after a start or gap before velocities are reported",
                                        lo=2, hi=64, integer=True)
    debounce_close_samples: int = setting(3, "samples", "consecutive closed readings that accept a contact",
                                          lo=1, hi=200, integer=True)
    debounce_open_samples: int = setting(3, "samples", "consecutive open readings that accept a lift-off",
                                         lo=1, hi=200, integer=True)
    # Sensor-fault detection, motor vs joint encoder (rabbit_control.supervision.faults, (b)). Chosen against the
    # quantisation: healthy |motor - joint| < 0.503 mrad (incremental, 12500 counts/joint rev) + 0.767 mrad (joint
    # rounding now and at the alignment) = 1.27 mrad; 3 mrad is 2.4x that bound (a step of >= 9 motor counts is
    # always caught, >= 4 sometimes). The nominal 30-step walk's largest |motor - joint| is ~1 mrad (a test).
    # 5 samples (7.5 ms) of persistence: a step fault persists, a one-sample glitch does not count.
    check_encoder_faults: bool = setting(True, "bool", "detect and name motor/joint encoder disagreements as sensor faults")
    encoder_fault_tolerance_rad: float = setting(0.003, "rad", "|motor - joint encoder| above this, persisting, is a "
                                                 "sensor fault of that joint (quantisation bound: 1.27 mrad)",
                                                 lo=1e-4, hi=1.0)
    encoder_fault_persistence_samples: int = setting(5, "samples", "consecutive samples above the tolerance that "
                                                     "declare the fault", lo=1, hi=10000, integer=True)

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


def _counts4(x, field: str, cycle: int) -> list:
    """Four integer counts as Python ints (the checks of :func:`_int_array`, taken cheaply for the
    common inputs: a tuple/list of ints, or an integer array of a message)."""
    tx = type(x)
    if tx is tuple or tx is list:
        if len(x) == 4 and type(x[0]) is int and type(x[1]) is int and type(x[2]) is int and type(x[3]) is int:
            return list(x)
    elif tx is np.ndarray and x.shape == (4,) and x.dtype.kind in "iu":
        return x.tolist()
    return _int_array(x, 4, field, cycle).tolist()


def _int_scalar(x, field: str, cycle: int) -> int:
    if type(x) is int:
        return x
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, np.integer)):
        raise InputError(f"RawSensors.{field} (cycle {cycle}): expected an integer count, got {x!r}")
    return int(x)


_new = object.__new__
_set = object.__setattr__
_PI = math.pi
_TWO_PI = 2.0 * math.pi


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
        # Per-cycle constants as Python floats: the step works on scalars (four joints; numpy's
        # per-call overhead on 4-vectors costs more than the arithmetic). Same operations, same order,
        # so the same IEEE results as the array form (encoders.EncoderScales).
        sc = self.scales
        self._jr = float(sc.joint_rad_per_count)
        self._mr = float(sc.motor_rad_per_count)
        self._tr = float(sc.torso_rad_per_count)
        self._br = float(sc.boom_rad_per_count)
        self._radius = float(sc.boom_radius_m)
        self._pivot = float(sc.boom_pivot_height_m)
        self._joint_off = tuple(float(o) for o in self._offsets.tolist())
        self._torso_off = float(c.torso_offset_rad)
        self._surge_off = float(c.boom_surge_offset_rad)
        self._pitch_off = float(c.boom_pitch_offset_rad)
        self._x0 = float(c.boom_x_offset_m)
        self._tol = float(c.motor_mismatch_tolerance_rad)
        self._use_motor = c.position_source == "motor"
        self._zero4: Optional[tuple] = None   # the motor zero as floats
        # sensor faults (supervision.faults.MotorJointCheck): called only when a residual is above the tolerance
        self.encoder_faults = MotorJointCheck(tol_rad=c.encoder_fault_tolerance_rad,
                                              persistence=c.encoder_fault_persistence_samples,
                                              motor_rad_per_count=self._mr)
        self.faults = self.encoder_faults.faults   # every SensorFault declared, in order (a rare event)
        self._ftol = float(c.encoder_fault_tolerance_rad) if c.check_encoder_faults else math.inf

    def shift_history(self, dq, dv) -> None:
        """The velocity window's past positions moved as if the robot had been ``dq`` [rad, m] off
        with rates ``dv`` more all along (a perturbed state, not a velocity spike)."""
        self._slope.shift(dq, dv)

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
        if type(cycle) is not int or cycle < 0:
            if isinstance(cycle, (bool, np.bool_)) or not isinstance(cycle, (int, np.integer)) or cycle < 0:
                raise InputError(f"RawSensors.cycle must be a non-negative integer, got {cycle!r}")
        if type(t_s) is not float or not math.isfinite(t_s):
            if not isinstance(t_s, (int, float, np.floating)) or not math.isfinite(t_s):
                raise InputError(f"RawSensors (cycle {cycle}): sample time must be finite, got {t_s!r}")
        last = self._last_cycle
        if last is None:
            return False
        if cycle <= last:
            raise InputError(f"RawSensors (cycle {cycle}): not after the last accepted cycle {self._last_cycle} "
                             f"(duplicate or out of order); sample dropped")
        return cycle > last + 1

    def _step(self, t_s, cycle, joint_counts, motor_counts, torso_counts, boom_surge_counts, boom_pitch_counts,
              contact) -> DriverOutput:
        gap = self._check_cycle(t_s, cycle)
        jc = _counts4(joint_counts, "joint_counts", cycle)
        mc = _counts4(motor_counts, "motor_counts", cycle)
        tc = _int_scalar(torso_counts, "torso_counts", cycle)
        sc = _int_scalar(boom_surge_counts, "boom_surge_counts", cycle)
        pc = _int_scalar(boom_pitch_counts, "boom_pitch_counts", cycle)
        if len(contact) != 2:
            raise InputError(f"RawSensors.contact (cycle {cycle}): expected two booleans, got {contact!r}")
        r0, r1 = contact
        if not ((type(r0) is bool or isinstance(r0, np.bool_)) and (type(r1) is bool or isinstance(r1, np.bool_))):
            raise InputError(f"RawSensors.contact (cycle {cycle}): expected two booleans, got {contact!r}")
        # ---- accepted: update the state ----
        # wrap(x) = (x + pi) % 2 pi - pi, as encoders.wrap_angle (Python's float % is numpy's remainder)
        pi, tp = _PI, _TWO_PI
        jr, mr = self._jr, self._mr
        o0, o1, o2, o3 = self._joint_off
        j0 = (jc[0] * jr + o0 + pi) % tp - pi
        j1 = (jc[1] * jr + o1 + pi) % tp - pi
        j2 = (jc[2] * jr + o2 + pi) % tp - pi
        j3 = (jc[3] * jr + o3 + pi) % tp - pi
        n0, n1, n2, n3 = mc[0] * mr, mc[1] * mr, mc[2] * mr, mc[3] * mr
        zero = self._zero4
        if zero is None:
            zero = self._zero4 = (j0 - n0, j1 - n1, j2 - n2, j3 - n3)
            self._motor_zero = np.array(zero)
        m0, m1, m2, m3 = zero[0] + n0, zero[1] + n1, zero[2] + n2, zero[3] + n3
        tol = self._tol
        d0, d1 = (m0 - j0 + pi) % tp - pi, (m1 - j1 + pi) % tp - pi
        d2, d3 = (m2 - j2 + pi) % tp - pi, (m3 - j3 + pi) % tp - pi
        mismatch = (abs(d0) > tol, abs(d1) > tol, abs(d2) > tol, abs(d3) > tol)
        ftol = self._ftol
        if abs(d0) > ftol or abs(d1) > ftol or abs(d2) > ftol or abs(d3) > ftol or self.encoder_faults.pending:
            self.encoder_faults.update(int(cycle), float(t_s), d0, d1, d2, d3)
        radius = self._radius
        x = radius * (sc * self._br + self._surge_off) + self._x0
        z = self._pivot + radius * math.sin(pc * self._br + self._pitch_off)
        pitch = (tc * self._tr + self._torso_off + pi) % tp - pi
        motor = np.array((m0, m1, m2, m3))
        if self._use_motor:
            pos = np.array((x, z, pitch, m0, m1, m2, m3))
        else:
            pos = np.array((x, z, pitch, j0, j1, j2, j3))
        slope = self._slope
        if gap:
            self.gaps += 1
            self.missed_cycles += int(cycle - self._last_cycle - 1)
            slope.reset()
            self._debounce.reset_pending()
        vel = slope.push(pos)
        raw = (bool(r0), bool(r1))
        deb = self._debounce.update(raw)
        self._last_cycle = int(cycle)
        pos.setflags(write=False)
        vel.setflags(write=False)
        motor.setflags(write=False)
        bounces = self._debounce.bounces
        fill = slope._fill
        out = _new(DriverOutput)
        _set(out, "__dict__", {
            "cycle": int(cycle), "t_s": float(t_s), "position": pos, "velocity": vel,
            "velocity_valid": fill >= slope.min_samples, "velocity_delay_s": 0.5 * max(fill - 1, 0) * slope.period_s,
            "motor_position": motor, "encoder_mismatch": mismatch, "raw_contact": raw, "contact": deb,
            "bounces": (bounces[0], bounces[1]), "gap": gap, "gaps": self.gaps, "missed_cycles": self.missed_cycles,
            "rejected": self.rejected})
        return out
