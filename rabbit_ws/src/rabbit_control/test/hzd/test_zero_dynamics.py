"""The swing-phase zero dynamics (seed eq. 13, 15) against the full seven-DOF model."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rabbit_description.dynamics import constrained_dynamics
from rabbit_description.model import B
from rabbit_control.hzd.outputs import h0
from rabbit_control.hzd.surface import surface_points
from rabbit_control.hzd.zero_dynamics import ZeroDynamics, surface_dynamics

THETAS = np.linspace(-0.21, 0.28, 6)


@pytest.fixture(scope="module")
def terms(rabbit, geometry, gait):
    pts = surface_points(geometry, gait.alpha, gait.theta_plus, gait.theta_minus, THETAS)
    return surface_dynamics(rabbit, rabbit.create_data(), pts)


def test_inertia_times_theta_dot_is_the_angular_momentum_about_the_stance_foot(rabbit, terms):
    data = rabbit.create_data()
    for j in range(THETAS.size):
        q, dq = terms.points.q[j], terms.points.dq[j]
        for rate in (0.4, 1.3):
            sigma = rabbit.angular_momentum_about_foot(data, q, dq * rate, 0)
            assert sigma == pytest.approx(terms.inertia[j] * rate, rel=1e-12)


def test_com_offset_is_the_model_centre_of_mass(rabbit, terms):
    data = rabbit.create_data()
    for j in range(THETAS.size):
        assert terms.com_x[j] == pytest.approx(rabbit.center_of_mass(data, terms.points.q[j])[0], abs=1e-14)


def test_theta_ddot_of_the_seven_dof_model_obeys_seed_eq_15(rabbit, geometry, gait, terms):
    """sigma_dot = m g x_c with sigma = I theta_dot  =>  theta_ddot = (m g x_c - I' theta_dot^2) / I."""
    h = 1e-6
    up = surface_dynamics(rabbit, rabbit.create_data(),
                          surface_points(geometry, gait.alpha, gait.theta_plus, gait.theta_minus, THETAS + h))
    down = surface_dynamics(rabbit, rabbit.create_data(),
                            surface_points(geometry, gait.alpha, gait.theta_plus, gait.theta_minus, THETAS - h))
    d_inertia = (up.inertia - down.inertia) / (2 * h)
    mg = rabbit.total_mass_kg * rabbit.params.gravity_mps2
    for rate in (0.3, 1.0, 1.7):
        th_dot = np.full(THETAS.size, rate)
        expected = (mg * terms.com_x - d_inertia * rate**2) / terms.inertia
        np.testing.assert_allclose(terms.theta_ddot(th_dot), expected, rtol=1e-6, atol=1e-6)


def test_constraint_torques_produce_the_surface_acceleration_and_forces(rabbit, terms):
    """Forward dynamics with u* applied (seed eq. 1/3) moves the robot exactly along Z."""
    data = rabbit.create_data()
    rate = 1.1
    th_dot = np.full(THETAS.size, rate)
    u = terms.constraint_torque(th_dot)
    F = terms.ground_force(th_dot)
    th_dd = terms.theta_ddot(th_dot)
    for j in range(THETAS.size):
        q, dq, ddq = terms.points.q[j], terms.points.dq[j], terms.points.ddq[j]
        qdd, force = constrained_dynamics(rabbit, data, q, dq * rate, B @ u[j], [0])
        np.testing.assert_allclose(qdd, dq * th_dd[j] + ddq * rate**2, atol=1e-9)
        np.testing.assert_allclose(force[0], F[j], rtol=1e-10, atol=1e-8)


def test_pinned_robot_driven_by_u_star_stays_on_Z_and_follows_the_zero_dynamics(rabbit, gait, analysis):
    """A full seven-DOF simulation of one step, stance foot pinned, torques u*(theta, theta_dot)."""
    data = rabbit.create_data()
    zd = ZeroDynamics(rabbit, gait.alpha, gait.theta_plus, gait.theta_minus)
    start = zd.terms(np.array([gait.theta_plus]))
    x0 = np.concatenate([start.points.q[0], start.points.dq[0] * analysis.theta_dot[0]])

    def rhs(t, x):
        q, v = x[:7], x[7:]
        th, th_dot = rabbit.virtual_leg_angle_rate(data, q, v, 0)
        T = zd.terms(np.array([th]))
        u = T.u2[0] * th_dot**2 + T.u0[0]
        return np.concatenate([v, constrained_dynamics(rabbit, data, q, v, B @ u, [0])[0]])

    def impact(t, x):
        return rabbit.virtual_leg_angle(data, x[:7], 0) - gait.theta_minus
    impact.terminal, impact.direction = True, 1

    sol = solve_ivp(rhs, (0.0, 2.0), x0, method="DOP853", rtol=1e-11, atol=1e-11, events=impact)
    assert sol.status == 1, "the step never reached theta_minus"
    assert sol.t[-1] == pytest.approx(analysis.step_period_s, rel=1e-7)
    worst_y, worst_rate, worst_sigma = 0.0, 0.0, 0.0
    sigma_sq_plus = analysis.delta_zero_sq * analysis.sigma_minus_sq
    for x in sol.y.T[:: max(1, sol.y.shape[1] // 60)]:
        q, v = x[:7], x[7:]
        th, th_dot = rabbit.virtual_leg_angle_rate(data, q, v, 0)
        T = zd.terms(np.array([th]))
        worst_y = max(worst_y, np.max(np.abs(h0(q, 0) - T.points.hd[:, 0])))
        sigma_zd = np.sqrt(sigma_sq_plus - 2 * analysis.v_zero_at(th)[0])   # seed eq. (15) integrated
        worst_rate = max(worst_rate, abs(th_dot - sigma_zd / T.inertia[0]))
        worst_sigma = max(worst_sigma, abs(rabbit.angular_momentum_about_foot(data, q, v, 0) - sigma_zd))
    assert worst_y < 1e-8          # y stays 0 [rad]
    assert worst_rate < 1e-7       # theta_dot [rad/s]
    assert worst_sigma < 1e-6      # sigma [kg m^2/s]
