"""The restricted Poincaré map of the hybrid zero dynamics (seed eq. 16-18, Fig. 12d):
analytic delta_zero^2, fixed point and period against the zero dynamics integrated in time."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rabbit_control.hzd.zero_dynamics import ZeroDynamics


@pytest.fixture(scope="module")
def zd(rabbit, gait):
    return ZeroDynamics(rabbit, gait.alpha, gait.theta_plus, gait.theta_minus)


def simulate_step(zd, sigma_plus):
    """Integrate seed eq. (15) from (theta_plus, sigma_plus): (sigma at theta_minus or None, duration [s])."""
    def reached(t, z):
        return z[0] - zd.theta_minus
    reached.terminal, reached.direction = True, 1

    def fell_back(t, z):
        return z[1]
    fell_back.terminal, fell_back.direction = True, -1

    sol = solve_ivp(zd.rhs, (0.0, 5.0), [zd.theta_plus, sigma_plus], method="DOP853", rtol=1e-12, atol=1e-12,
                    events=(reached, fell_back))
    if sol.t_events[0].size:
        return float(sol.y_events[0][0][1]), float(sol.t_events[0][0])
    return None, float(sol.t[-1])


def test_fixed_point_sigma_star_is_a_fixed_point_of_the_simulated_hzd(zd, analysis):
    sigma_minus, duration = simulate_step(zd, analysis.delta_zero * analysis.sigma_minus)
    assert sigma_minus == pytest.approx(analysis.sigma_minus, rel=1e-7)
    assert duration == pytest.approx(analysis.step_period_s, rel=1e-7)


def test_analytic_delta_zero_sq_is_the_contraction_of_the_simulated_poincare_map(zd, analysis):
    """zeta = sigma^2/2 at theta_minus: (zeta_k+1 - zeta*) / (zeta_k - zeta*) = delta^2 (seed eq. 18)."""
    zeta_star = 0.5 * analysis.sigma_minus**2
    sigma = 1.15 * analysis.sigma_minus
    ratios = []
    for _ in range(4):
        nxt, _ = simulate_step(zd, analysis.delta_zero * sigma)
        ratios.append((0.5 * nxt**2 - zeta_star) / (0.5 * sigma**2 - zeta_star))
        sigma = nxt
    np.testing.assert_allclose(ratios, analysis.delta_zero_sq, atol=1e-4)
    # and sigma itself converges to the fixed point (stable orbit)
    assert abs(sigma - analysis.sigma_minus) < 0.15 * analysis.sigma_minus * analysis.delta_zero_sq**3


def test_poincare_map_formula_equals_one_simulated_step(zd, analysis):
    for factor in (0.9, 1.0, 1.3):
        s0 = factor * analysis.sigma_minus
        simulated, _ = simulate_step(zd, analysis.delta_zero * s0)
        assert analysis.poincare_map(s0) == pytest.approx(simulated, rel=1e-7)


def test_v_zero_max_is_the_barrier_a_step_must_cross(zd, analysis):
    """Below sigma+ = sqrt(2 V_max) the robot falls back before theta_minus; above it, it steps (eq. 17)."""
    barrier = math.sqrt(2.0 * analysis.v_zero_max)
    below, _ = simulate_step(zd, barrier * (1 - 1e-4))
    above, _ = simulate_step(zd, barrier * (1 + 1e-4))
    assert below is None
    assert above is not None
    assert math.isnan(analysis.poincare_map(barrier * (1 - 1e-4) / analysis.delta_zero))


def test_existence_and_stability_conditions_of_the_shipped_gait(analysis):
    d2 = analysis.delta_zero_sq
    assert d2 / (1 - d2) * analysis.v_zero_minus + analysis.v_zero_max < 0   # seed eq. (17)
    assert 0 < d2 < 1                                                         # seed eq. (18)
    assert analysis.exists and analysis.stable


def test_when_eq_17_fails_the_simulated_hzd_falls_back_within_a_few_steps(rabbit, gait):
    """The shipped gait with the torso upright at impact: delta^2 < 1 but the orbit's energy cannot
    carry it over V_max (eq. 17 fails); from a fast start the steps slow down until one falls back."""
    from rabbit_control.hzd.analysis import analyze_gait
    from rabbit_control.hzd.design import GaitParametrisation

    param = GaitParametrisation(rabbit, gait.degree)
    p = param.vector(gait)
    p[1] = 0.0                     # torso pitch at impact [rad]
    upright = param.gait(p)
    a = analyze_gait(upright, rabbit)
    assert 0 < a.delta_zero_sq < 1 and not a.exists and not a.stable
    assert np.isnan(a.figures()["speed_mps"])
    zd = ZeroDynamics(rabbit, upright.alpha, upright.theta_plus, upright.theta_minus)
    sigma, steps = 2.0 * math.sqrt(2 * a.v_zero_max) / a.delta_zero, 0
    while sigma is not None and steps < 20:
        sigma, _ = simulate_step(zd, a.delta_zero * sigma)
        steps += 1
    assert sigma is None and steps < 20


def mirrored(q, v, foot_x):
    """The same state with the legs' coordinates swapped and x shifted: the new stance leg becomes leg 0
    at the origin (RABBIT is symmetric, so this equals relabelling)."""
    q, v = q.copy(), v.copy()
    q[[3, 4, 5, 6]], v[[3, 4, 5, 6]] = q[[5, 6, 3, 4]], v[[5, 6, 3, 4]]
    q[0] -= foot_x
    return q, v


def test_full_order_hybrid_simulation_contracts_at_delta_zero_sq(rabbit, gait, analysis, zd):
    """Seven-DOF model, stance foot pinned, torques u*, rigid impacts (seed eq. 5) and relabelling:
    started on Z off the orbit, sigma- approaches sigma* with ratio delta_zero^2 in sigma^2/2."""
    from rabbit_description.dynamics import constrained_dynamics, impact_map
    from rabbit_description.model import B

    data = rabbit.create_data()

    def rhs(t, x):
        q, v = x[:7], x[7:]
        th, th_dot = rabbit.virtual_leg_angle_rate(data, q, v, 0)
        T = zd.terms(np.array([th]))
        return np.concatenate([v, constrained_dynamics(rabbit, data, q, v, B @ (T.u2[0] * th_dot**2 + T.u0[0]), [0])[0]])

    def impact(t, x):
        return rabbit.virtual_leg_angle(data, x[:7], 0) - gait.theta_minus
    impact.terminal, impact.direction = True, 1

    start = zd.terms(np.array([gait.theta_plus]))
    sigma_plus = analysis.delta_zero * 1.2 * analysis.sigma_minus
    q, v = start.points.q[0], start.points.dq[0] * sigma_plus / start.inertia[0]
    zeta_star = 0.5 * analysis.sigma_minus**2
    zetas = []
    for _ in range(3):
        sol = solve_ivp(rhs, (0.0, 2.0), np.concatenate([q, v]), method="DOP853", rtol=1e-10, atol=1e-10, events=impact)
        assert sol.status == 1
        q, v = sol.y[:7, -1], sol.y[7:, -1]
        zetas.append(0.5 * rabbit.angular_momentum_about_foot(data, q, v, 0) ** 2)
        v, _ = impact_map(rabbit, data, q, v, [1])
        q, v = mirrored(q, v, rabbit.foot_position(data, q, 1)[0])
    ratios = [(b - zeta_star) / (a - zeta_star) for a, b in zip(zetas, zetas[1:])]
    np.testing.assert_allclose(ratios, analysis.delta_zero_sq, atol=1e-4)
