"""Motor vs joint encoder faults in the driver core (rabbit_control.supervision.faults.MotorJointCheck):
a lost motor count is named by joint within the persistence, a slipping joint encoder is called a
slip, and quantisation alone never trips the check."""
import math

import numpy as np

from rabbit_control.driver import EncoderDriver, EncoderDriverConfig
from rabbit_description.parameters import load_parameters

P = load_parameters()
T = P.sample_period_s
RES_J = 2 * math.pi / P.joint_encoder_counts_per_rev
RES_M = 2 * math.pi / (P.motor_encoder_counts_per_rev * P.gear_ratio)


def _sample(joints, motor_extra=(0, 0, 0, 0), joint_extra=(0, 0, 0, 0)):
    joints = np.asarray(joints, dtype=float)
    return dict(joint_counts=(np.round(joints / RES_J).astype(np.int64) + np.asarray(joint_extra)).tolist(),
                motor_counts=(np.floor(joints / RES_M).astype(np.int64) - np.asarray(motor_extra)).tolist(),
                torso_counts=0, boom_surge_counts=0, boom_pitch_counts=0, contact=(True, True))


def _joints(k):
    return 0.4 * np.sin(2 * math.pi * k * T * np.array([1.0, 1.3, 0.7, 1.1]) + np.arange(4))


def test_quantisation_alone_is_no_fault_and_outputs_are_unchanged():
    drv = EncoderDriver(P)
    off = EncoderDriver(P, EncoderDriverConfig(check_encoder_faults=False))
    worst = 0.0
    for k in range(4000):
        a = drv.step(k * T, k, **_sample(_joints(k)))
        b = off.step(k * T, k, **_sample(_joints(k)))
        assert a.position.tobytes() == b.position.tobytes() and a.encoder_mismatch == b.encoder_mismatch
        worst = max(worst, float(np.max(np.abs(a.motor_position - a.position[3:]))))
    assert drv.faults == []
    bound = RES_M + RES_J
    print(f"\nquantisation: worst |motor - joint| {worst * 1e3:.3f} mrad, bound {bound * 1e3:.3f} mrad, "
          f"tolerance {drv.config.encoder_fault_tolerance_rad * 1e3:.1f} mrad")
    assert worst < bound < drv.config.encoder_fault_tolerance_rad


def test_lost_motor_counts_are_named_by_joint_within_the_persistence():
    drv = EncoderDriver(P)
    n = drv.config.encoder_fault_persistence_samples
    for k in range(300):
        drv.step(k * T, k, **_sample(_joints(k), motor_extra=(0, 0, 8, 0) if k >= 200 else (0, 0, 0, 0)))
    assert len(drv.faults) == 1
    f = drv.faults[0]
    assert f.fault == "motor_joint_encoder:right_hip" and "lost motor encoder counts" in f.detail
    assert f.first_cycle >= 200 and f.cycle - 200 <= n - 1 + 1
    print(f"\nlost 8 motor counts on right_hip at cycle 200: declared at cycle {f.cycle} "
          f"({f.cycle - 200 + 1} samples); {f.text()}")


def test_a_stuck_joint_encoder_is_named_as_a_slip_of_that_joint():
    drv = EncoderDriver(P)
    stuck = None
    for k in range(600):
        j = _joints(k)
        if k >= 300:
            stuck = j[1] if stuck is None else stuck
            extra = (0, int(round(stuck / RES_J)) - int(round(j[1] / RES_J)), 0, 0)
        else:
            extra = (0, 0, 0, 0)
        drv.step(k * T, k, **_sample(j, joint_extra=extra))
    names = [f.fault for f in drv.faults]
    assert names == ["motor_joint_encoder:left_knee"], names
    print(f"\n{drv.faults[0].text()}")
