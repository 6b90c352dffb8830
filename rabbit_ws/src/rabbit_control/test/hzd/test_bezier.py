"""Bézier polynomials: values, derivatives (against finite differences) and end points."""
from math import comb

import numpy as np
import pytest

from rabbit_control.hzd.bezier import bezier, bezier_all, bezier_derivative

RNG = np.random.default_rng(7)
ALPHA = RNG.normal(size=(4, 7))  # 4 outputs, degree 6


def bernstein_sum(alpha, s):
    M = alpha.shape[-1] - 1
    return sum(alpha[..., k] * comb(M, k) * s**k * (1 - s) ** (M - k) for k in range(M + 1))


@pytest.mark.parametrize("s", [0.0, 0.13, 0.5, 0.91, 1.0])
def test_value_is_the_bernstein_sum(s):
    np.testing.assert_allclose(bezier(ALPHA, s), bernstein_sum(ALPHA, s), rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("s", [0.05, 0.3, 0.62, 0.95])
def test_first_and_second_derivatives_match_central_differences(s):
    h = 1e-5
    d1_fd = (bezier(ALPHA, s + h) - bezier(ALPHA, s - h)) / (2 * h)
    d2_fd = (bezier(ALPHA, s + h) - 2 * bezier(ALPHA, s) + bezier(ALPHA, s - h)) / h**2
    np.testing.assert_allclose(bezier_derivative(ALPHA, s, 1), d1_fd, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(bezier_derivative(ALPHA, s, 2), d2_fd, rtol=1e-4, atol=1e-4)


def test_end_points_give_the_coefficients_used_by_impact_invariance():
    M = ALPHA.shape[1] - 1
    np.testing.assert_allclose(bezier(ALPHA, 0.0), ALPHA[:, 0], atol=1e-15)
    np.testing.assert_allclose(bezier(ALPHA, 1.0), ALPHA[:, M], atol=1e-15)
    np.testing.assert_allclose(bezier_derivative(ALPHA, 0.0), M * (ALPHA[:, 1] - ALPHA[:, 0]), atol=1e-12)
    np.testing.assert_allclose(bezier_derivative(ALPHA, 1.0), M * (ALPHA[:, M] - ALPHA[:, M - 1]), atol=1e-12)


def test_array_of_phases_equals_the_phases_one_by_one():
    s = np.linspace(0.0, 1.0, 9)
    b, db, ddb = bezier_all(ALPHA, s)
    assert b.shape == (4, 9)
    for j, sj in enumerate(s):
        one = bezier_all(ALPHA, sj)
        for arr, ref in zip((b, db, ddb), one):
            np.testing.assert_allclose(arr[:, j], ref, rtol=1e-13, atol=1e-12)


def test_derivative_beyond_the_degree_is_zero():
    assert np.all(bezier_derivative(ALPHA[0, :3], 0.4, order=3) == 0.0)
    assert bezier_derivative(ALPHA[0, :3], np.array([0.1, 0.2]), order=3).shape == (2,)
