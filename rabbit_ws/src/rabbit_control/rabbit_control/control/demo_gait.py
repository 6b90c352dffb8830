"""A hand-built, kinematically consistent gait for unit tests and benchmarks of the cores.

Not an optimised gait (that is `rabbit gait design`, rabbit_control.hzd): no claim of
a periodic orbit or of stability is made for it. What it does satisfy, by construction:
- symmetric: theta_plus = -theta_0, theta_minus = +theta_0;
- at s = 0 and s = 1 both feet are on the ground (equal knee flexion, virtual legs at
  -/+ theta_0), with the swing foot behind the hip at s = 0 and ahead at s = 1;
- position impact invariance: relabelling the configuration at s = 1 gives the one at s = 0;
- the swing foot clears the ground in mid-step (knee flexed).
"""
from __future__ import annotations

import math

import numpy as np

from rabbit_control.hzd.gait import Gait
from rabbit_description.parameters import RabbitParameters


def hand_built_gait(params: RabbitParameters, *, theta0_rad: float = 0.2, pitch_rad: float = 0.05,
                    knee_rad: float = 0.15, swing_knee_peak_rad: float = 0.8, name: str = "hand_built_test") -> Gait:
    """A degree-6 Bézier gait with the properties of the module docstring."""
    lf, lt = params.femur.length_m, params.tibia.length_m
    beta = math.atan2(lt * math.sin(knee_rad), lf + lt * math.cos(knee_rad))   # virtual leg behind the femur
    hip_front = -theta0_rad - pitch_rad - beta     # a leg whose foot is ahead of the hip by theta0
    hip_rear = theta0_rad - pitch_rad - beta
    k, pk = knee_rad, swing_knee_peak_rad
    alpha = np.array([
        np.linspace(hip_front, hip_rear, 7),                               # stance hip
        [k, k, k + 0.04, k + 0.05, k + 0.04, k, k],                         # stance knee
        np.linspace(hip_rear, hip_front, 7),                               # swing hip
        [k, k + 0.35, pk, pk + 0.1, pk, k + 0.35, k],                        # swing knee
    ])
    return Gait(name=name, alpha=alpha, theta_plus=-theta0_rad, theta_minus=theta0_rad,
                model_fingerprint=params.fingerprint(), figures={}, source="rabbit_control.control.demo_gait")
