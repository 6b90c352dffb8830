"""Fault injection on what the board reads, and disturbances of the plant during a run (rclpy-free).

Two declared config classes (``rabbit_runtime.settings.setting()``), applied by the
:class:`~rabbit_sim_bridge.simulator.Simulator` to the plant and its sensors only -- the
controller never sees them except through the sensor stream:

- :class:`SensorFaultConfig` -- encoder bias, drift [rad/s] and seeded noise per angle
  channel, a stuck contact switch, lost / duplicated samples, lost incremental encoder counts
  (the switch bounce itself is SensorConfig's ``bounce_s``);
- :class:`DisturbanceConfig` -- pushes at a given step and phase s in [0, 1] (forward or
  backward, as many as wanted) and a start perturbed off the given initial state.

``SensorConfig`` (io/sensors.py) inherits both, so their fields are the bridge's parameters
(``rabbit walk --set sim_bridge.fault_bias_rad=[0,0,0,0,0.01]``) through the SensorConfig the
node already builds and hands to the Simulator. Every default is "off": with no fault and no
disturbance the simulator's results are bit-for-bit those without this module.

Angle channels (5-vectors): (torso, left_hip, left_knee, right_hip, right_knee). A bias, drift
or noise on a joint channel is an error of the joint's measured angle: both its absolute
encoder and its motor encoder (gear ratio times the angle) read angle + error.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional, Tuple

from rabbit_runtime.settings import setting, validate_config
from rabbit_sim_bridge.plant.errors import ConfigError

CHANNELS = ("torso", "left_hip", "left_knee", "right_hip", "right_knee")
SWITCH_FAULTS = ("none", "left_closed", "left_open", "right_closed", "right_open")
JOINTS = ("none", "left_hip", "left_knee", "right_hip", "right_knee")
_ZERO5 = (0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class SensorFaultConfig:
    """Sensor faults: what the board reads differs from the plant as specified (all off by default)."""

    fault_bias_rad: tuple = setting(_ZERO5, "rad", "constant error added to the measured angles (torso, left_hip, "
                                    "left_knee, right_hip, right_knee)", length=5, lo=-1.0, hi=1.0)
    fault_drift_rad_s: tuple = setting(_ZERO5, "rad/s", "error growing at this rate from t = 0 on the same five "
                                       "angles (seed: a drifting torso encoder)", length=5, lo=-1.0, hi=1.0)
    fault_noise_rad: tuple = setting(_ZERO5, "rad", "standard deviation of Gaussian noise on the same five angles, "
                                     "every sample (seeded by fault_seed)", length=5, lo=0.0, hi=1.0)
    fault_seed: int = setting(0, "1", "seed of the sensor-noise random numbers", lo=0, hi=2**31 - 1, integer=True)
    fault_switch: str = setting("none", "-", "a contact switch stuck closed or open from fault_switch_from_s on",
                                choices=SWITCH_FAULTS)
    fault_switch_from_s: float = setting(0.0, "s", "sim time the stuck switch fault begins", lo=0.0, hi=1e6)
    fault_lost_sample_cycles: tuple = setting((), "cycles", "samples lost: their counts are the previous sample's "
                                              "(the board read nothing new)", length=0, lo=0, hi=2**62, integer=True,
                                              kind="int[]")
    fault_lost_sample_every: int = setting(0, "cycles", "also lose every N-th sample (cycles N, 2N, ...); 0 = off",
                                           lo=0, hi=10**9, integer=True)
    fault_duplicate_sample_cycles: tuple = setting((), "cycles", "samples duplicated: sample k carries sample k-1's "
                                                   "counts again and k+1 carries k's (one sample late), k+2 is on "
                                                   "time", length=0, lo=0, hi=2**62, integer=True, kind="int[]")
    fault_lost_count_joint: str = setting("none", "-", "a motor (incremental) encoder that misses edges",
                                          choices=JOINTS)
    fault_lost_count_at_s: float = setting(0.0, "s", "sim time the edges are missed", lo=0.0, hi=1e6)
    fault_lost_counts: int = setting(0, "counts", "edges missed then (the count is off by this from then on; "
                                     "negative = extra edges)", lo=-10**6, hi=10**6, integer=True)

    def __post_init__(self) -> None:
        validate_config(self)

    @property
    def any_fault(self) -> bool:
        return (any(self.fault_bias_rad) or any(self.fault_drift_rad_s) or any(self.fault_noise_rad)
                or self.fault_switch != "none" or bool(self.fault_lost_sample_cycles)
                or bool(self.fault_lost_sample_every) or bool(self.fault_duplicate_sample_cycles)
                or (self.fault_lost_count_joint != "none" and self.fault_lost_counts != 0))


@dataclass(frozen=True)
class Push:
    """One scheduled push: during step ``step`` (impacts seen so far) at phase ``s``."""

    step: int
    s: float
    force_n: float        # + forward, - backward (horizontal, at the hip)
    duration_s: float

    def text(self) -> str:
        return f"{self.step}:{self.s:g}:{self.force_n:g}:{self.duration_s:g}"


def parse_push(text: str, where: str = "pushes") -> Push:
    """``STEP:S:FORCE_N:DURATION_S`` (e.g. ``8:0.5:-80:0.1``, a backward push mid-step 8)."""
    parts = str(text).split(":")
    try:
        if len(parts) != 4:
            raise ValueError
        step, s, force, dur = int(parts[0]), float(parts[1]), float(parts[2]), float(parts[3])
    except ValueError:
        raise ConfigError(f"{where}: {text!r} is not STEP:S:FORCE_N:DURATION_S (e.g. 8:0.5:-80:0.1)") from None
    if step < 0 or not (0.0 <= s <= 1.0) or not math.isfinite(force) or abs(force) > 5000.0 \
            or not math.isfinite(dur) or not (0.0 <= dur <= 10.0):
        raise ConfigError(f"{where}: {text!r}: STEP >= 0, S in [0, 1], |FORCE| <= 5000 N, DURATION in [0, 10] s")
    return Push(step, s, force, dur)


@dataclass(frozen=True)
class DisturbanceConfig:
    """Disturbances of the plant during a run: pushes at a step and phase, a perturbed start."""

    pushes: tuple = setting((), "-", "hip pushes STEP:S:FORCE_N:DURATION_S (step = impacts seen by the plant, s = "
                            "the stance leg's phase in [0, 1], force + forward / - backward); as many as wanted",
                            length=0, kind="str[]")
    push_theta_range_rad: Optional[tuple] = setting(
        None, "rad", "(theta_plus, theta_minus) defining a push's phase s; unset = measured by the plant at each "
        "impact (the new stance leg's theta after it, the old one's before it)", optional=True, length=2,
        lo=-1.5, hi=1.5, kind="float[]")
    initial_offset_rad: tuple = setting(_ZERO5, "rad", "start off the given initial state: added to (base_pitch, "
                                        "stance hip, stance knee, swing hip, swing knee); single-support starts only "
                                        "(the stance foot stays pinned)", length=5, lo=-0.5, hi=0.5)
    initial_offset_rad_s: tuple = setting(_ZERO5, "rad/s", "added to the rates of the same five angles",
                                          length=5, lo=-10.0, hi=10.0)

    def __post_init__(self) -> None:
        validate_config(self)
        for p in self.pushes:
            parse_push(p, f"{type(self).__name__}.pushes")

    @property
    def push_list(self) -> List[Push]:
        return sorted((parse_push(p) for p in self.pushes), key=lambda p: (p.step, p.s))

    @property
    def perturbs_start(self) -> bool:
        return any(self.initial_offset_rad) or any(self.initial_offset_rad_s)


def applied(cfg) -> dict:
    """The faults and disturbances in force in ``cfg`` (a SensorConfig), compactly: non-default fields only."""
    from dataclasses import fields
    out = {}
    for cls in (SensorFaultConfig, DisturbanceConfig):
        for f in fields(cls):
            v = getattr(cfg, f.name)
            if v != f.default:
                out[f.name] = list(v) if isinstance(v, tuple) else v
    return out


def stuck_switch(fault: str) -> Tuple[int, bool] | None:
    """(leg, reading) of a stuck-switch fault, or None."""
    if fault == "none":
        return None
    side, state = fault.split("_")
    return (0 if side == "left" else 1), state == "closed"
