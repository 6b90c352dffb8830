"""The encoder driver: counts -> angles within the quantisation bound, velocities with the
stated delay, debounced contacts, and rejection of malformed or out-of-order samples."""
import math

import numpy as np
import pytest

from rabbit_control.driver import EncoderDriver, EncoderDriverConfig, FixedLagSlope
from rabbit_control.errors import InputError
from rabbit_description.errors import ParameterError
from rabbit_description.parameters import load_parameters

P = load_parameters()
T = P.sample_period_s
RES_J = 2 * math.pi / P.joint_encoder_counts_per_rev
RES_M = 2 * math.pi / (P.motor_encoder_counts_per_rev * P.gear_ratio)
RES_T = 2 * math.pi / P.torso_encoder_counts_per_rev
RES_B = 2 * math.pi / P.boom_encoder_counts_per_rev


def encode(x_m, z_m, pitch, joints, *, offsets=(0, 0, 0, 0), motor_zero=(0, 0, 0, 0), contact=(False, False)):
    """What an ideal rounding encoder set reports for the true state (the inverse of the driver)."""
    joints = np.asarray(joints, dtype=float)
    return dict(joint_counts=np.round((joints - offsets) / RES_J).astype(np.int32),
                motor_counts=np.round((joints - motor_zero) / RES_M).astype(np.int32),
                torso_counts=int(round(pitch / RES_T)),
                boom_surge_counts=int(round(x_m / P.boom_radius_m / RES_B)),
                boom_pitch_counts=int(round(math.asin((z_m - P.boom_pivot_height_m) / P.boom_radius_m) / RES_B)),
                contact=contact)


def test_every_sensor_decodes_within_half_a_count():
    rng = np.random.default_rng(0)
    offsets = (0.1, -0.2, 0.05, 0.3)
    drv = EncoderDriver(P, EncoderDriverConfig(joint_offsets_rad=offsets))
    for k in range(200):
        x, z, pitch = rng.uniform(-5, 50), rng.uniform(0.3, 0.9), rng.uniform(-0.6, 0.6)
        joints = rng.uniform(-2.5, 2.5, 4)
        out = drv.step(k * T, k, **encode(x, z, pitch, joints, offsets=offsets))
        assert abs(out.position[0] - x) <= P.boom_radius_m * RES_B / 2 + 1e-12
        assert abs(out.position[1] - z) <= P.boom_radius_m * RES_B / 2 + 1e-12
        assert abs(out.position[2] - pitch) <= RES_T / 2 + 1e-12
        np.testing.assert_array_less(np.abs(out.position[3:] - joints), RES_J / 2 + 1e-12)


def test_absolute_counts_reported_modulo_one_turn_decode_alike():
    drv_signed, drv_mod = EncoderDriver(P), EncoderDriver(P)
    joints = np.array([-2.0, 0.3, -0.7, 1.2])
    s = encode(0.0, 0.8, -0.1, joints)
    m = dict(s, joint_counts=s["joint_counts"] % P.joint_encoder_counts_per_rev,
             torso_counts=s["torso_counts"] % P.torso_encoder_counts_per_rev)
    np.testing.assert_allclose(drv_signed.step(0.0, 0, **s).position, drv_mod.step(0.0, 0, **m).position, atol=1e-12)


def test_motor_encoders_align_to_the_joint_encoders_and_decode_within_their_bound():
    rng = np.random.default_rng(1)
    zero = rng.uniform(-1, 1, 4)   # the motor counters started at an arbitrary angle
    drv = EncoderDriver(P, EncoderDriverConfig(position_source="motor"))
    for k in range(100):
        joints = rng.uniform(-2.0, 2.0, 4)
        out = drv.step(k * T, k, **encode(0.0, 0.8, 0.0, joints, motor_zero=zero))
        # alignment on the first sample costs one joint half-count, each reading one motor half-count twice
        np.testing.assert_array_less(np.abs(out.position[3:] - joints), RES_J / 2 + RES_M + 1e-12)
        assert not any(out.encoder_mismatch)


def test_a_slipping_motor_encoder_is_flagged_as_a_mismatch():
    drv = EncoderDriver(P, EncoderDriverConfig(motor_mismatch_tolerance_rad=0.01))
    joints = np.array([0.1, 0.2, 0.3, 0.4])
    drv.step(0.0, 0, **encode(0.0, 0.8, 0.0, joints))
    s = encode(0.0, 0.8, 0.0, joints)
    s["motor_counts"] = s["motor_counts"] + np.array([0, 0, 40, 0])   # 40 counts = 0.02 rad at the joint
    assert drv.step(T, 1, **s).encoder_mismatch == (False, False, True, False)


def test_a_ramp_of_whole_counts_is_differentiated_exactly():
    drv = EncoderDriver(P)
    c = drv.config
    for k in range(20):
        joints = np.array([3, -2, 5, 1]) * k * RES_J
        out = drv.step(k * T, k, **encode(0.0, 0.8, 0.0, joints))
        if k + 1 < c.velocity_min_samples:
            assert not out.velocity_valid and np.all(np.isnan(out.velocity))
        else:
            assert out.velocity_valid
            np.testing.assert_allclose(out.velocity[3:], np.array([3, -2, 5, 1]) * RES_J / T, rtol=1e-9)


def test_constant_acceleration_is_estimated_exactly_with_a_delay_of_half_the_window():
    window = 7
    f = FixedLagSlope(1, window, 3, T)
    a = 4.0  # rad/s^2
    for k in range(30):
        t = k * T
        v = f.push(np.array([0.5 * a * t * t]))
        if k >= window - 1:
            assert f.delay_s() == pytest.approx(3 * T)          # (7 - 1)/2 cycles = 4.5 ms
            assert v[0] == pytest.approx(a * (t - f.delay_s()), abs=1e-9)


def test_quantised_sine_velocity_matches_the_delayed_derivative_within_the_quantisation_bound():
    drv = EncoderDriver(P)
    m = drv.config.velocity_window_samples
    w, amp = 2 * math.pi * 3.0, 0.4                        # 3 Hz, 0.4 rad: a walking-like joint motion
    c = np.arange(m) - (m - 1) / 2
    gain = float(c @ np.sin(w * T * c)) / (w * T * float(c @ c))   # the fit's exact gain for a sinusoid
    quant = 0.5 * RES_J * float(np.sum(np.abs(c))) / (T * float(c @ c))   # worst case of +/- half a count
    delay = drv.velocity_delay_cycles * T
    worst = worst_undelayed = 0.0
    for k in range(400):
        t = k * T
        out = drv.step(t, k, **encode(0.0, 0.8, 0.0, np.full(4, amp * math.sin(w * t))))
        if k >= m:
            err = out.velocity[3:] - gain * amp * w * math.cos(w * (t - delay))
            worst = max(worst, float(np.max(np.abs(err))))
            err0 = out.velocity[3:] - amp * w * math.cos(w * t)
            worst_undelayed = max(worst_undelayed, float(np.max(np.abs(err0))))
    assert worst <= quant + 1e-9
    assert worst_undelayed > 3 * quant      # the stated delay is real, not hidden in the tolerance


def test_a_bounce_shorter_than_the_debounce_is_rejected_and_counted():
    n = 4
    drv = EncoderDriver(P, EncoderDriverConfig(debounce_close_samples=n))
    pattern = [True] * (n - 1) + [False] * 5 + [True] * (n - 1) + [False] * 5
    for k, closed in enumerate(pattern):
        out = drv.step(k * T, k, **encode(0.0, 0.8, 0.0, np.zeros(4), contact=(closed, False)))
        assert out.contact == (False, False)
    assert out.bounces == (2, 0)


def test_a_real_contact_is_accepted_on_the_nth_closed_sample():
    n = 4
    drv = EncoderDriver(P, EncoderDriverConfig(debounce_close_samples=n, debounce_open_samples=2))
    seen = [drv.step(k * T, k, **encode(0.0, 0.8, 0.0, np.zeros(4), contact=(False, True))).contact[1]
            for k in range(10)]
    assert seen == [False] * (n - 1) + [True] * (10 - n + 1)
    # lift-off after 2 open samples
    seen = [drv.step((10 + k) * T, 10 + k, **encode(0.0, 0.8, 0.0, np.zeros(4))).contact[1] for k in range(4)]
    assert seen == [True, False, False, False]


def test_a_gap_restarts_the_velocity_fit_without_a_spike_and_is_counted():
    drv = EncoderDriver(P)
    rate = 4 * RES_J / T
    cycles = list(range(10)) + list(range(15, 30))           # cycles 10..14 lost
    for k in cycles:
        out = drv.step(k * T, k, **encode(0.0, 0.8, 0.0, np.full(4, 4 * k * RES_J)))
        if k == 15:
            assert out.gap and out.gaps == 1 and out.missed_cycles == 5
            assert not out.velocity_valid and np.all(np.isnan(out.velocity))
        elif k >= 15 + drv.config.velocity_min_samples - 1:
            np.testing.assert_allclose(out.velocity[3:], rate, rtol=1e-9)


def test_duplicate_and_out_of_order_cycles_are_rejected_and_leave_the_state_unchanged():
    drv = EncoderDriver(P)
    s = encode(0.0, 0.8, 0.0, np.zeros(4))
    drv.step(0.0, 5, **s)
    with pytest.raises(InputError, match=r"cycle 5\): not after the last accepted cycle 5"):
        drv.step(0.0, 5, **s)
    with pytest.raises(InputError, match="cycle 3"):
        drv.step(0.0, 3, **s)
    out = drv.step(T, 6, **s)
    assert out.rejected == 2 and not out.gap and out.gaps == 0


@pytest.mark.parametrize("field, value, message", [
    ("joint_counts", [1.5, 0, 0, 0], "RawSensors.joint_counts"),
    ("joint_counts", [1, 2, 3], "RawSensors.joint_counts"),
    ("motor_counts", [0, 0, 0, float("nan")], "RawSensors.motor_counts"),
    ("torso_counts", 1.0, "RawSensors.torso_counts"),
    ("boom_pitch_counts", None, "RawSensors.boom_pitch_counts"),
    ("contact", (True,), "RawSensors.contact"),
    ("contact", (1, 0), "RawSensors.contact"),
])
def test_malformed_fields_are_rejected_with_the_field_and_cycle_named(field, value, message):
    drv = EncoderDriver(P)
    s = dict(encode(0.0, 0.8, 0.0, np.zeros(4)), **{field: value})
    with pytest.raises(InputError, match=message + r".*cycle 7"):
        drv.step(0.0, 7, **s)
    assert drv.rejected == 1


def test_non_finite_sample_time_is_rejected():
    with pytest.raises(InputError, match="sample time must be finite"):
        EncoderDriver(P).step(float("nan"), 0, **encode(0.0, 0.8, 0.0, np.zeros(4)))


@pytest.mark.parametrize("kwargs, field", [
    ({"velocity_window_samples": 1}, "EncoderDriverConfig.velocity_window_samples"),
    ({"velocity_window_samples": 5, "velocity_min_samples": 6}, "EncoderDriverConfig.velocity_min_samples"),
    ({"joint_offsets_rad": (0.0, 0.0, 4.0, 0.0)}, r"EncoderDriverConfig.joint_offsets_rad\[2\]"),
    ({"position_source": "tachometer"}, "EncoderDriverConfig.position_source"),
    ({"debounce_close_samples": 2.5}, "EncoderDriverConfig.debounce_close_samples"),
])
def test_bad_configuration_names_the_parameter(kwargs, field):
    with pytest.raises(ParameterError, match=field):
        EncoderDriverConfig(**kwargs)
