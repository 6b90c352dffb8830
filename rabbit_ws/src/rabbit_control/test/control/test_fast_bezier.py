"""The controller's power-basis evaluation of a gait equals the Bernstein form of hzd.bezier,
and the hold rule outside s in [0, 1] keeps hd continuous with zero derivatives."""
import numpy as np
import pytest

from rabbit_control.control import GaitEvaluator, PowerBasisCurves, hand_built_gait
from rabbit_control.hzd.bezier import bezier_all
from rabbit_control.hzd.gait import load_gait, library_gait_path
from rabbit_description.parameters import load_parameters


@pytest.mark.parametrize("degree", [3, 6, 9])
def test_power_basis_equals_the_bernstein_form_with_derivatives(degree):
    alpha = np.random.default_rng(degree).normal(0.0, 0.5, (4, degree + 1))
    curves = PowerBasisCurves(alpha)
    for s in np.linspace(0.0, 1.0, 23):
        for mine, ref in zip(curves.evaluate(s), bezier_all(alpha, s)):
            np.testing.assert_allclose(mine, ref, rtol=1e-10, atol=1e-10)


def test_the_evaluator_matches_gait_desired_inside_the_step():
    gait = load_gait(library_gait_path("walk_0p75"))
    ev = GaitEvaluator(gait)
    for theta in np.linspace(gait.theta_plus, gait.theta_minus, 17):
        hd, dhd, ddhd, s = ev.desired(theta)
        for mine, ref in zip((hd, dhd, ddhd), gait.desired(theta)):
            np.testing.assert_allclose(mine, ref, rtol=1e-10, atol=1e-10)
        assert s == pytest.approx(gait.s_of_theta(theta))


def test_outside_the_step_hd_is_held_with_zero_derivatives_and_the_offset_moves_both_hips():
    gait = hand_built_gait(load_parameters())
    ev = GaitEvaluator(gait)
    end, _, _, _ = ev.desired(gait.theta_minus)
    past, dhd, ddhd, s = ev.desired(gait.theta_minus + 0.1)
    assert s > 1.0
    np.testing.assert_allclose(past, end, atol=1e-12)
    assert not dhd.any() and not ddhd.any()
    lean, _, _, _ = ev.desired(0.0, torso_offset_rad=0.07)
    plain, _, _, _ = ev.desired(0.0)
    np.testing.assert_allclose(plain - lean, [0.07, 0.0, 0.07, 0.0], atol=1e-12)
