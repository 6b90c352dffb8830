"""RABBIT's encoder counts as angles and distances (seed Table 1; RawSensors.msg).

    joint angle  [rad] = wrap(counts * 2 pi / joint_cpr + offset)      absolute, 8192 counts/rev
    motor angle  [rad] = counts * 2 pi / (motor_cpr * gear) + zero      incremental, 250 x 50 = 12500
    torso pitch  [rad] = wrap(counts * 2 pi / torso_cpr + offset)      + = leaning forward
    boom surge   [m]   = boom_radius * (counts * 2 pi / boom_cpr + offset) + x0   distance travelled
    boom pitch   [m]   = pivot_height + boom_radius * sin(counts * 2 pi / boom_cpr + offset)  hip height

``wrap`` maps to [-pi, pi), so an absolute encoder reporting 0..cpr-1 and one
reporting signed counts decode alike. A decoded angle is within half a count of the
truth when the encoder rounds, within one count when it truncates.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rabbit_description.parameters import RabbitParameters

TWO_PI = 2.0 * math.pi


def wrap_angle(x):
    """Angle(s) mapped to [-pi, pi) [rad]."""
    return (np.asarray(x) + math.pi) % TWO_PI - math.pi


@dataclass(frozen=True)
class EncoderScales:
    """Radians per count of every encoder, and the boom geometry, from the parameter file."""

    joint_rad_per_count: float
    motor_rad_per_count: float     # at the joint (after the gear)
    torso_rad_per_count: float
    boom_rad_per_count: float
    boom_radius_m: float
    boom_pivot_height_m: float

    @classmethod
    def from_parameters(cls, p: RabbitParameters) -> "EncoderScales":
        return cls(joint_rad_per_count=TWO_PI / p.joint_encoder_counts_per_rev,
                   motor_rad_per_count=TWO_PI / (p.motor_encoder_counts_per_rev * p.gear_ratio),
                   torso_rad_per_count=TWO_PI / p.torso_encoder_counts_per_rev,
                   boom_rad_per_count=TWO_PI / p.boom_encoder_counts_per_rev,
                   boom_radius_m=p.boom_radius_m,
                   boom_pivot_height_m=p.boom_pivot_height_m)

    def joint_angles(self, counts: np.ndarray, offsets_rad: np.ndarray) -> np.ndarray:
        return wrap_angle(counts * self.joint_rad_per_count + offsets_rad)

    def torso_pitch(self, counts: int, offset_rad: float) -> float:
        return float(wrap_angle(counts * self.torso_rad_per_count + offset_rad))

    def boom_distance(self, counts: int, offset_rad: float, x0_m: float) -> float:
        return self.boom_radius_m * (counts * self.boom_rad_per_count + offset_rad) + x0_m

    def boom_hip_height(self, counts: int, offset_rad: float) -> float:
        return self.boom_pivot_height_m + self.boom_radius_m * math.sin(counts * self.boom_rad_per_count + offset_rad)
