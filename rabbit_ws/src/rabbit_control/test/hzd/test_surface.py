"""The configuration on Z: the model agrees that the stance foot is pinned, theta is the
virtual-leg angle and h0 = hd; the theta-derivatives match finite differences."""
import numpy as np
import pytest

from rabbit_control.hzd.outputs import h0
from rabbit_control.hzd.surface import surface_points

THETAS = np.linspace(-0.2, 0.27, 7)


@pytest.mark.parametrize("stance", [0, 1])
def test_on_Z_the_stance_foot_stays_at_its_point_and_theta_is_the_virtual_leg_angle(rabbit, geometry, gait, stance):
    data = rabbit.create_data()
    pts = surface_points(geometry, gait.alpha, gait.theta_plus, gait.theta_minus, THETAS, stance=stance, foot_x_m=1.3)
    for j, th in enumerate(THETAS):
        q = pts.q[j]
        np.testing.assert_allclose(rabbit.foot_position(data, q, stance), [1.3, 0.0], atol=1e-13)
        assert rabbit.virtual_leg_angle(data, q, stance) == pytest.approx(th, abs=1e-13)
        np.testing.assert_allclose(h0(q, stance), gait.desired(th)[0], atol=1e-13)


def test_q_prime_and_q_second_match_central_differences(geometry, gait):
    h = 1e-5
    pts = surface_points(geometry, gait.alpha, gait.theta_plus, gait.theta_minus, THETAS)
    up = surface_points(geometry, gait.alpha, gait.theta_plus, gait.theta_minus, THETAS + h)
    down = surface_points(geometry, gait.alpha, gait.theta_plus, gait.theta_minus, THETAS - h)
    np.testing.assert_allclose(pts.dq, (up.q - down.q) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(pts.ddq, (up.q - 2 * pts.q + down.q) / h**2, atol=2e-4)


def test_pinned_foot_velocity_is_zero_along_Z(rabbit, geometry, gait):
    data = rabbit.create_data()
    pts = surface_points(geometry, gait.alpha, gait.theta_plus, gait.theta_minus, THETAS)
    for q, dq in zip(pts.q, pts.dq):
        np.testing.assert_allclose(rabbit.foot_velocity(data, q, dq, 0), [0.0, 0.0], atol=1e-12)


def test_both_feet_touch_the_ground_at_the_ends_of_the_step(rabbit, geometry, gait):
    data = rabbit.create_data()
    pts = surface_points(geometry, gait.alpha, gait.theta_plus, gait.theta_minus,
                         np.array([gait.theta_plus, gait.theta_minus]))
    for q in pts.q:
        assert rabbit.foot_position(data, q, 1)[1] == pytest.approx(0.0, abs=1e-12)
    # the start of a step is the end of the previous one relabelled: the swing foot trails by a step length
    length = rabbit.foot_position(data, pts.q[1], 1)[0]
    assert rabbit.foot_position(data, pts.q[0], 1)[0] == pytest.approx(-length, abs=1e-12)
