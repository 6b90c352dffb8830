"""The fast per-cycle evaluators (hzd.fast) equal the reference forms beside them, to 1e-12
on random inputs: the power basis equals the Bernstein form of hzd.bezier, the gait
evaluator equals Gait.desired, and the scalar surface state equals hzd.surface's
vectorised surface_points; the hold rule outside s in [0, 1] keeps hd continuous with zero
derivatives; the list form is the array form, bit for bit."""
import numpy as np
import pytest

from rabbit_control.control import GaitEvaluator as ControlGaitEvaluator
from rabbit_control.control import PowerBasisCurves as ControlPowerBasisCurves
from rabbit_control.control import constraint_surface_state as control_constraint_surface_state
from rabbit_control.control import hand_built_gait
from rabbit_control.hzd.bezier import bezier_all
from rabbit_control.hzd.fast import GaitEvaluator, PowerBasisCurves, constraint_surface_state, surface_state
from rabbit_control.hzd.gait import Gait, library_gait_path, load_gait
from rabbit_control.hzd.outputs import VirtualLegGeometry
from rabbit_control.hzd.surface import surface_points
from rabbit_description.parameters import load_parameters

P = load_parameters()
GEO = VirtualLegGeometry(P.femur.length_m, P.tibia.length_m)
TOL = dict(rtol=1e-12, atol=1e-12)


def random_gait(rng, degree=6):
    """A gait-like set of coefficients: angles of order 1 rad over a theta range of about 0.5 rad."""
    theta_plus = rng.uniform(-0.3, -0.15)
    theta_minus = rng.uniform(0.15, 0.35)
    alpha = rng.uniform(-1.2, 1.2, (4, degree + 1))
    alpha[1] = np.abs(alpha[1]) + 0.1      # knees flexed, as on every gait (keeps the legs' geometry regular)
    alpha[3] = np.abs(alpha[3]) + 0.1
    return Gait(name="random", alpha=alpha, theta_plus=theta_plus, theta_minus=theta_minus, model_fingerprint="")


def test_the_control_package_still_exports_the_fast_evaluators():
    assert ControlPowerBasisCurves is PowerBasisCurves
    assert ControlGaitEvaluator is GaitEvaluator
    assert control_constraint_surface_state is constraint_surface_state


@pytest.mark.parametrize("degree", [3, 6, 9])
def test_power_basis_equals_the_bernstein_form_with_derivatives(degree):
    rng = np.random.default_rng(degree)
    alpha = rng.normal(0.0, 0.5, (4, degree + 1))
    curves = PowerBasisCurves(alpha)
    for s in np.concatenate(([0.0, 1.0], rng.uniform(0.0, 1.0, 200))):
        mine, ref = curves.evaluate(s), bezier_all(alpha, s)
        np.testing.assert_allclose(mine[0], ref[0], **TOL)
        np.testing.assert_allclose(curves.value(s), ref[0], **TOL)
        # the derivatives' coefficients grow with the degree (M (M-1) for b''): relative to that scale
        np.testing.assert_allclose(mine[1], ref[1], rtol=1e-12, atol=1e-12 * degree)
        np.testing.assert_allclose(mine[2], ref[2], rtol=1e-12, atol=1e-12 * degree * degree)


@pytest.mark.parametrize("name", ["walk_0p50", "walk_0p75", "walk_1p00"])
def test_the_evaluator_matches_gait_desired_inside_the_step(name):
    gait = load_gait(library_gait_path(name))
    ev = GaitEvaluator(gait)
    rng = np.random.default_rng(5)
    for theta in np.concatenate(([gait.theta_plus, gait.theta_minus],
                                 rng.uniform(gait.theta_plus, gait.theta_minus, 200))):
        hd, dhd, ddhd, s = ev.desired(theta)
        for mine, ref in zip((hd, dhd, ddhd), gait.desired(theta)):
            np.testing.assert_allclose(mine, ref, **TOL)
        assert s == pytest.approx(gait.s_of_theta(theta), abs=1e-15)


def test_the_list_form_is_the_array_form_bit_for_bit():
    rng = np.random.default_rng(11)
    for _ in range(50):
        gait = random_gait(rng)
        ev = GaitEvaluator(gait)
        span = gait.theta_minus - gait.theta_plus
        for theta in rng.uniform(gait.theta_plus - 0.3 * span, gait.theta_minus + 0.3 * span, 20):
            offset = rng.uniform(-0.1, 0.1)
            arrays = ev.desired(theta, offset)
            lists = ev.desired_values(theta, offset)
            for a, b in zip(arrays[:3], lists[:3]):
                assert np.asarray(a).tolist() == b
            assert arrays[3] == lists[3]
        assert ev.posture() == ev.desired(gait.theta_plus)[0].tolist()


def test_outside_the_step_hd_is_held_with_zero_derivatives_and_the_offset_moves_both_hips():
    gait = hand_built_gait(P)
    ev = GaitEvaluator(gait)
    end, _, _, _ = ev.desired(gait.theta_minus)
    past, dhd, ddhd, s = ev.desired(gait.theta_minus + 0.1)
    assert s > 1.0
    np.testing.assert_allclose(past, end, atol=1e-12)
    assert not dhd.any() and not ddhd.any()
    before, dhd, ddhd, s = ev.desired(gait.theta_plus - 0.1)
    assert s < 0.0
    np.testing.assert_allclose(before, ev.desired(gait.theta_plus)[0], atol=1e-12)
    assert not dhd.any() and not ddhd.any()
    lean, _, _, _ = ev.desired(0.0, torso_offset_rad=0.07)
    plain, _, _, _ = ev.desired(0.0)
    np.testing.assert_allclose(plain - lean, [0.07, 0.0, 0.07, 0.0], atol=1e-12)


def test_the_scalar_surface_state_equals_the_vectorised_surface_on_random_inputs():
    rng = np.random.default_rng(3)
    for _ in range(40):
        gait = random_gait(rng)
        ev = GaitEvaluator(gait)
        for _ in range(10):
            st = int(rng.integers(2))
            theta = rng.uniform(gait.theta_plus, gait.theta_minus)
            theta_dot = rng.uniform(-2.0, 2.0)
            offset = rng.uniform(-0.1, 0.1)
            anchor = (rng.uniform(-5.0, 5.0), rng.uniform(-0.01, 0.01))
            q, v = constraint_surface_state(GEO, ev, st, theta, theta_dot, torso_offset_rad=offset, anchor_xz=anchor)
            alpha = gait.alpha.copy()
            alpha[[0, 2]] -= offset                      # the lean offset on both hip targets
            ref = surface_points(GEO, alpha, gait.theta_plus, gait.theta_minus, np.array([theta]), stance=st,
                                 foot_x_m=anchor[0])
            q_ref = ref.q[0].copy()
            q_ref[1] += anchor[1]
            np.testing.assert_allclose(q, q_ref, **TOL)
            np.testing.assert_allclose(v, ref.dq[0] * theta_dot, **TOL)
            # a Gait is accepted as well as its evaluator; hd given as arrays or lists alike
            q2, v2 = constraint_surface_state(GEO, gait, st, theta, theta_dot, torso_offset_rad=offset, anchor_xz=anchor)
            assert q2.tolist() == q.tolist() and v2.tolist() == v.tolist()
            hd, dhd, _, _ = ev.desired(theta, offset)
            q3, v3 = surface_state(GEO, hd, dhd, st, theta, theta_dot, anchor)
            assert q3.tolist() == q.tolist() and v3.tolist() == v.tolist()
