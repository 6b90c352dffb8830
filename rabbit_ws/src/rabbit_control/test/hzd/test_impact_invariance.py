"""Impact invariance of Z (Westervelt et al. 2003) and delta_zero (seed eq. 16)."""
import numpy as np
import pytest

from rabbit_description.dynamics import impact_map
from rabbit_control.hzd.design import GaitParametrisation
from rabbit_control.hzd.impact import end_of_step, impact_on_surface, impose_impact_invariance
from rabbit_control.hzd.surface import surface_points


def post_impact_on_Z(geometry, gait, impact):
    """The point of Z (new stance leg 1, its foot where the swing foot struck) at theta_plus."""
    pts = surface_points(geometry, gait.alpha, gait.theta_plus, gait.theta_minus, np.array([gait.theta_plus]),
                         stance=1, foot_x_m=float(impact.swing_foot_minus[0]))
    return pts.q[0], pts.dq[0]


def perturbed_gaits(rabbit, gait, n=3):
    """Gaits with every free coefficient moved at random, invariance imposed by the parametrisation."""
    param = GaitParametrisation(rabbit, gait.degree)
    p = param.vector(gait)
    rng = np.random.default_rng(3)
    return [param.gait(p + rng.normal(scale=0.03, size=p.size)) for _ in range(n)]


def test_post_impact_state_of_a_step_ending_on_Z_lands_on_Z(rabbit, geometry, gait):
    for g in [gait] + perturbed_gaits(rabbit, gait):
        imp = impact_on_surface(rabbit, rabbit.create_data(), geometry, g.alpha, g.theta_plus, g.theta_minus)
        q_z, dq_z = post_impact_on_Z(geometry, g, imp)
        np.testing.assert_allclose(imp.q_minus, q_z, atol=1e-9)                           # positions on Z
        np.testing.assert_allclose(imp.v_plus, dq_z * imp.theta_dot_plus_rate, atol=1e-9)  # velocities on Z


def test_without_the_invariance_construction_the_post_impact_state_leaves_Z(rabbit, geometry, gait):
    alpha = gait.alpha.copy()
    alpha[:, 1] += 0.02   # alpha_1 no longer from the impact map
    g = type(gait)(name="broken", alpha=alpha, theta_plus=gait.theta_plus, theta_minus=gait.theta_minus,
                   model_fingerprint=gait.model_fingerprint)
    imp = impact_on_surface(rabbit, rabbit.create_data(), geometry, g.alpha, g.theta_plus, g.theta_minus)
    _, dq_z = post_impact_on_Z(geometry, g, imp)
    assert np.max(np.abs(imp.v_plus - dq_z * imp.theta_dot_plus_rate)) > 1e-3


def test_imposing_invariance_only_changes_alpha_0_and_alpha_1(rabbit, geometry, gait):
    alpha = gait.alpha.copy()
    alpha[:, :2] = 0.0
    fixed, _ = impose_impact_invariance(rabbit, rabbit.create_data(), geometry, alpha, gait.theta_plus, gait.theta_minus)
    np.testing.assert_allclose(fixed, gait.alpha, atol=1e-12)


def test_angular_momentum_about_the_impacting_foot_is_conserved(rabbit, geometry, gait):
    data = rabbit.create_data()
    imp = impact_on_surface(rabbit, data, geometry, gait.alpha, gait.theta_plus, gait.theta_minus)
    before = rabbit.angular_momentum_about(data, imp.q_minus, imp.v_minus, imp.swing_foot_minus)
    assert imp.sigma_plus_rate == pytest.approx(before, rel=1e-12)
    # the impulse is what the seven-DOF impact map gives
    v_plus, impulse = impact_map(rabbit, data, imp.q_minus, imp.v_minus, [1])
    np.testing.assert_allclose(imp.v_plus, v_plus, atol=1e-14)
    np.testing.assert_allclose(rabbit.foot_velocity(data, imp.q_minus, v_plus, 1), [0.0, 0.0], atol=1e-12)


def test_delta_zero_is_sigma_plus_over_sigma_minus_on_Z(rabbit, geometry, gait, analysis):
    """sigma+ = I(theta_plus) theta_dot+ on the new stance leg: delta_zero = I+ theta_dot+ / (I- theta_dot-)."""
    imp = analysis.impact
    i_plus, i_minus = analysis.dynamics.inertia[0], analysis.dynamics.inertia[-1]
    assert analysis.delta_zero == pytest.approx(i_plus * imp.theta_dot_plus_rate / i_minus, rel=1e-9)
    assert 0.0 < analysis.delta_zero < 1.0   # the impact dissipates


@pytest.mark.parametrize("theta_minus, pitch, k_st, k_sw", [(0.25, 0.1, 0.2, 0.3), (0.3, -0.05, 0.1, 0.45)])
def test_end_of_step_puts_the_swing_foot_on_the_ground(rabbit, geometry, theta_minus, pitch, k_st, k_sw):
    alpha_m, theta_plus, reach = end_of_step(geometry, theta_minus, pitch, k_st, k_sw)
    assert reach > 0 and theta_plus < 0
    alpha = np.tile(alpha_m[:, None], (1, 7))
    q = surface_points(geometry, alpha, theta_plus, theta_minus, np.array([theta_minus])).q[0]
    data = rabbit.create_data()
    assert rabbit.foot_position(data, q, 1)[1] == pytest.approx(0.0, abs=1e-12)
    assert rabbit.virtual_leg_angle(data, q, 1) == pytest.approx(theta_plus, abs=1e-12)
    assert q[2] == pytest.approx(pitch, abs=1e-12)
