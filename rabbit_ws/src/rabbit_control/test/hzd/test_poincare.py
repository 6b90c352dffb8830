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
