"""The estimator against ground truth built with RabbitModel: the stance foot pinned, the
anchor carried from step to step, and invalid estimates on stale or inconsistent input."""
import math

import numpy as np
import pytest

from rabbit_control.commutation import LEG_NONE
from rabbit_control.driver import EncoderDriver
from rabbit_control.estimation import Estimator, EstimatorConfig
from rabbit_control.errors import InputError
from rabbit_description.model import HIP, IPITCH, IX, IZ, KNEE, RabbitModel


@pytest.fixture(scope="module")
def rabbit():
    return RabbitModel()


def pinned_truth(rabbit, rng, stance, foot_xz=(0.3, 0.0)):
    """A random single-support state with foot ``stance`` still at ``foot_xz``, the other foot above the ground."""
    data = rabbit.create_data()
    while True:
        q = np.zeros(7)
        q[IPITCH] = rng.uniform(-0.3, 0.3)
        q[HIP[stance]] = rng.uniform(-0.5, 0.3)
        q[KNEE[stance]] = rng.uniform(0.05, 0.6)
        q[HIP[1 - stance]] = rng.uniform(-0.6, 0.4)
        q[KNEE[1 - stance]] = rng.uniform(0.1, 1.2)
        foot = rabbit.foot_position(data, q, stance)
        q[IX], q[IZ] = foot_xz[0] - foot[0], foot_xz[1] - foot[1]
        if rabbit.foot_position(data, q, 1 - stance)[1] > foot_xz[1]:
            break
    v = rng.normal(0.0, 1.0, 7)
    v[:2] = 0.0
    J = rabbit.foot_jacobian(data, q, stance)
    v[:2] = -np.linalg.solve(J[:, :2], J[:, 2:] @ v[2:])
    # independent check of the construction: the pinned foot does not move (central difference)
    h = 1e-6
    fd = (rabbit.foot_position(data, q + h * v, stance) - rabbit.foot_position(data, q - h * v, stance)) / (2 * h)
    assert np.max(np.abs(fd)) < 1e-6
    return q, v


def measured(q, v):
    """What the driver reports: the boom's hip position (here exact) and the angles."""
    return q.copy(), v.copy()


@pytest.mark.parametrize("stance", [0, 1])
def test_exact_angles_reproduce_the_pinned_ground_truth(rabbit, stance):
    rng = np.random.default_rng(10 + stance)
    data = rabbit.create_data()
    for k in range(15):
        q, v = pinned_truth(rabbit, rng, stance)
        est = Estimator(rabbit).step(0.0, k, *measured(q, v), stance)
        assert est.valid, est.reason
        np.testing.assert_allclose(est.q, q, atol=1e-12)
        np.testing.assert_allclose(est.v, v, atol=1e-12)
        theta, theta_dot = rabbit.virtual_leg_angle_rate(data, q, v, stance)
        assert est.theta == pytest.approx(theta, abs=1e-12)
        assert est.theta_dot == pytest.approx(theta_dot, abs=1e-10)
        assert est.sigma == pytest.approx(rabbit.angular_momentum_about_foot(data, q, v, stance), abs=1e-10)
        com, vcom = rabbit.center_of_mass(data, q, v)
        np.testing.assert_allclose(est.com, com, atol=1e-12)
        np.testing.assert_allclose(est.com_velocity, vcom, atol=1e-12)
        np.testing.assert_allclose(est.swing_foot, rabbit.foot_position(data, q, 1 - stance), atol=1e-12)
        np.testing.assert_allclose(est.swing_foot_velocity, rabbit.foot_velocity(data, q, v, 1 - stance), atol=1e-10)
        np.testing.assert_allclose(est.hip, q[:2], atol=1e-12)
        np.testing.assert_allclose(est.anchor, [0.3, 0.0], atol=1e-12)
        assert est.boom_height_error == pytest.approx(0.0, abs=1e-12)


def test_sigma_rate_is_gravity_about_the_pinned_foot(rabbit):
    """seed eq. (8)/(15): on the pinned model sigma_dot = m g x_c whatever the torques."""
    from rabbit_description.dynamics import constrained_dynamics
    rng = np.random.default_rng(3)
    data = rabbit.create_data()
    m, g = rabbit.total_mass_kg, rabbit.params.gravity_mps2
    for _ in range(5):
        q, v = pinned_truth(rabbit, rng, 0)
        tau = np.zeros(7)
        tau[3:] = rng.normal(0, 30, 4)
        qdd, _ = constrained_dynamics(rabbit, data, q, v, tau, [0])
        h = 1e-6
        s1 = Estimator(rabbit).step(0.0, 0, q + h * v + 0.5 * h * h * qdd, v + h * qdd, 0).sigma
        s0 = Estimator(rabbit).step(0.0, 0, q - h * v + 0.5 * h * h * qdd, v - h * qdd, 0).sigma
        est = Estimator(rabbit).step(0.0, 0, q, v, 0)
        assert (s1 - s0) / (2 * h) == pytest.approx(m * g * (est.com[0] - est.anchor[0]), rel=1e-5, abs=1e-4)


def test_counts_from_the_driver_stay_within_the_quantisation_bound(rabbit):
    rng = np.random.default_rng(4)
    p = rabbit.params
    half = math.pi / p.joint_encoder_counts_per_rev        # half a joint count [rad] (torso: same cpr)
    lf, lt = p.femur.length_m, p.tibia.length_m
    for k in range(30):
        stance = k % 2
        q, v = pinned_truth(rabbit, rng, stance)
        res_b = 2 * math.pi / p.boom_encoder_counts_per_rev
        counts = dict(joint_counts=np.round(q[3:] / (2 * half)).astype(np.int32), motor_counts=np.zeros(4, np.int32),
                      torso_counts=int(round(q[IPITCH] / (2 * half))),
                      boom_surge_counts=int(round(q[IX] / p.boom_radius_m / res_b)),
                      boom_pitch_counts=int(round(math.asin((q[IZ] - p.boom_pivot_height_m) / p.boom_radius_m) / res_b)),
                      contact=(True, False))
        meas = EncoderDriver(p).step(0.0, 0, **counts)
        est = Estimator(rabbit, EstimatorConfig(initial_anchor_from_boom=False, initial_anchor_x_m=0.3)).step(
            0.0, 0, meas.position, v, stance)
        # femur angle off by <= 2 half-counts (pitch + hip), tibia by <= 3
        chain = (2 * lf + 3 * lt) * half
        assert np.max(np.abs(est.q[:2] - q[:2])) <= chain + 1e-12
        assert abs(est.theta - q_theta(rabbit, q, stance)) <= 3 * half + 1e-12
        assert np.max(np.abs(est.swing_foot - foot(rabbit, q, 1 - stance))) <= 2 * chain + 1e-12


def q_theta(rabbit, q, leg):
    return rabbit.virtual_leg_angle(rabbit.create_data(), q, leg)


def foot(rabbit, q, leg):
    return rabbit.foot_position(rabbit.create_data(), q, leg)


def test_at_a_leg_switch_the_new_stance_foot_becomes_the_anchor(rabbit):
    rng = np.random.default_rng(5)
    data = rabbit.create_data()
    q, v = pinned_truth(rabbit, rng, 0, foot_xz=(1.0, 0.0))
    est = Estimator(rabbit, EstimatorConfig(check_boom_consistency=False))
    first = est.step(0.0, 0, q, v, 0)
    swing = rabbit.foot_position(data, q, 1)
    second = est.step(0.0015, 1, q, v, 1)
    np.testing.assert_allclose(second.anchor, [swing[0], 0.0], atol=1e-12)     # put on the ground plane
    assert second.q[IX] == pytest.approx(first.q[IX], abs=1e-12)               # x carried over
    assert second.q[IZ] == pytest.approx(first.q[IZ] - swing[1], abs=1e-12)    # z re-referenced to the ground
    assert second.theta == pytest.approx(math.atan2(q[IX] - swing[0], q[IZ] - swing[1]), abs=1e-12)
    assert second.leg_switches == 1


def test_the_anchor_advances_one_step_length_per_step(rabbit):
    """Walking the hand-built gait's end poses: both feet on the ground, step length apart."""
    from rabbit_control.control import hand_built_gait
    from rabbit_control.hzd.outputs import VirtualLegGeometry
    from rabbit_control.hzd.surface import surface_points
    gait = hand_built_gait(rabbit.params)
    geo = VirtualLegGeometry(rabbit.params.femur.length_m, rabbit.params.tibia.length_m)
    est = Estimator(rabbit, EstimatorConfig(initial_anchor_from_boom=False, initial_anchor_x_m=0.0))
    cycle, stance = 0, 0
    for step in range(4):
        pts = surface_points(geo, gait.alpha, gait.theta_plus, gait.theta_minus,
                             np.array([gait.theta_plus, gait.theta_minus]), stance=stance)
        for q in pts.q:              # start and end of the step, the stance foot pinned
            out = est.step(cycle * 0.0015, cycle, q, np.zeros(7), stance)
            assert out.valid, out.reason
            cycle += 1
        step_length = out.swing_foot[0] - out.anchor[0]
        assert out.swing_foot[1] == pytest.approx(0.0, abs=1e-12)
        stance = 1 - stance
    assert step_length > 0.2
    out = est.step(cycle * 0.0015, cycle, pts.q[-1], np.zeros(7), stance)
    assert out.anchor[0] == pytest.approx(4 * step_length, abs=1e-9)
    assert out.leg_switches == 4


def test_standing_pins_the_front_foot(rabbit):
    q = rabbit.standing_configuration(stance_width_m=0.3, knee_rad=0.2)   # left foot ahead
    out = Estimator(rabbit).step(0.0, 0, q, np.zeros(7), LEG_NONE)
    assert out.valid and out.stance_leg == LEG_NONE and out.reference_leg == 0
    assert out.theta < 0 and out.swing_foot[1] == pytest.approx(0.0, abs=1e-12)
    q2 = q.copy()
    q2[[3, 4, 5, 6]] = q[[5, 6, 3, 4]]                                     # right foot ahead
    assert Estimator(rabbit).step(0.0, 0, q2, np.zeros(7), None).reference_leg == 1


def test_stale_and_non_finite_inputs_give_an_invalid_estimate_without_nan(rabbit):
    rng = np.random.default_rng(6)
    q, v = pinned_truth(rabbit, rng, 0)
    est = Estimator(rabbit)
    good = est.step(0.0, 10, q, v, 0)
    stale = est.step(0.0, 10, q, v, 0)
    assert not stale.valid and "stale" in stale.reason
    bad_v = v.copy()
    bad_v[4] = np.nan
    nv = est.step(0.0015, 11, q, bad_v, 0)
    assert not nv.valid and "velocity" in nv.reason
    bad_q = q.copy()
    bad_q[2] = np.inf
    nq = est.step(0.003, 12, bad_q, v, 0)
    assert not nq.valid and "position" in nq.reason
    for e in (stale, nv, nq):
        np.testing.assert_array_equal(e.q, good.q)
        assert np.all(np.isfinite(e.v)) and math.isfinite(e.sigma)
    assert nq.invalid_count == 3
    assert est.step(0.0045, 13, q, v, 0).valid


def test_a_boom_disagreeing_with_kinematics_invalidates_the_estimate(rabbit):
    q, v = pinned_truth(rabbit, np.random.default_rng(7), 1)
    meas = q.copy()
    meas[IZ] += 0.2
    out = Estimator(rabbit).step(0.0, 0, meas, v, 1)
    assert not out.valid and "boom" in out.reason
    assert out.boom_height_error == pytest.approx(0.2, abs=1e-12)
    assert Estimator(rabbit, EstimatorConfig(check_boom_consistency=False)).step(0.0, 0, meas, v, 1).valid


def test_the_wrong_stance_leg_is_detected_as_a_foot_below_the_ground(rabbit):
    data = rabbit.create_data()
    q = rabbit.standing_configuration(stance_width_m=0.3, knee_rad=0.1)
    q[KNEE[1]] += 0.6                                     # right foot lifted
    assert rabbit.foot_position(data, q, 1)[1] > 0.1
    assert Estimator(rabbit).step(0.0, 0, q, np.zeros(7), 0).valid
    out = Estimator(rabbit, EstimatorConfig(check_boom_consistency=False)).step(0.0, 0, q, np.zeros(7), 1)
    assert not out.valid and "below the ground" in out.reason


def test_malformed_calls_raise_input_error(rabbit):
    with pytest.raises(InputError, match="7 entries"):
        Estimator(rabbit).step(0.0, 0, np.zeros(5), np.zeros(7), 0)
    with pytest.raises(InputError, match="stance_leg"):
        Estimator(rabbit).step(0.0, 0, np.zeros(7), np.zeros(7), 2)
