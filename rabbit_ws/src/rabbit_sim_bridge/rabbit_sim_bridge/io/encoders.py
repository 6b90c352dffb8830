"""RABBIT's encoders as the dSPACE board read them (seed Table 1; parameter file, sensors).

Integer counts only; the hardware measures no velocities.

* Absolute encoders (the four joints, the torso angle): counts = round(angle N / 2 pi),
  rounding to the nearest count (half up, floor(x + 1/2)), so angle = counts 2 pi / N
  is within half a count of the truth; single-turn, wrapped into [-N/2, N/2).
* Incremental encoders (the motor shafts, the boom's surge): they count line edges
  crossed since power-on, counts = floor(phi N / 2 pi) - floor(phi_0 N / 2 pi), with
  phi_0 the angle at reset -- so the reading is off the true displacement by less than
  one count, the offset depending on where between two lines the shaft started.
  A motor shaft turns gear_ratio times the joint angle (50:1, so 12500 counts per
  joint revolution).
* The boom's pitch: the bar's elevation beta, hip height = pivot height + R sin(beta),
  homed at power-on (zero = bar horizontal), counted like an absolute encoder with the
  boom encoder's resolution. Surge: the bar's yaw, distance travelled = yaw R.
"""
from __future__ import annotations

import math

TWO_PI = 2.0 * math.pi


def absolute_counts(angle_rad: float, counts_per_rev: int) -> int:
    """Nearest count of a single-turn absolute encoder, in [-N/2, N/2)."""
    n = int(counts_per_rev)
    c = math.floor(angle_rad * n / TWO_PI + 0.5)
    return (c + n // 2) % n - n // 2


def incremental_counts(angle_rad: float, reference_rad: float, counts_per_rev: int) -> int:
    """Edges counted from ``reference_rad`` (the angle at power-on) to ``angle_rad``."""
    n = int(counts_per_rev)
    return math.floor(angle_rad * n / TWO_PI) - math.floor(reference_rad * n / TWO_PI)


def boom_pitch_angle_rad(hip_height_m: float, pivot_height_m: float, radius_m: float) -> float:
    """The bar's elevation beta [rad] with hip height = pivot + R sin(beta)."""
    s = (hip_height_m - pivot_height_m) / radius_m
    return math.asin(min(1.0, max(-1.0, s)))


def boom_surge_angle_rad(distance_m: float, radius_m: float) -> float:
    """The bar's yaw [rad] for a distance travelled along the circle of radius R."""
    return distance_m / radius_m
