"""rabbit_description.linalg gives the bits of the numpy expressions it replaces, and their errors."""
import warnings

import numpy as np
import pytest

from rabbit_description.linalg import solve, symmetric_from_upper


def _systems(rng, n):
    a = rng.standard_normal((n, n)) + n * np.eye(n) * rng.uniform(0.1, 2.0)
    return a, rng.standard_normal(n), rng.standard_normal((n, 4)), rng.standard_normal((4, n)).T  # the last: strided


@pytest.mark.parametrize("n", range(1, 12))
def test_solve_is_np_linalg_solve_bit_for_bit(n):
    rng = np.random.default_rng(n)
    for _ in range(50):
        a, b1, b2, b3 = _systems(rng, n)
        for b in (b1, b2, b3):
            got, want = solve(a, b), np.linalg.solve(a, b)
            assert got.shape == want.shape
            assert got.tobytes() == want.tobytes()


def test_solve_of_an_ill_conditioned_system_is_still_the_same_bits():
    a = np.array([[1.0, 1.0], [1.0, 1.0 + 1e-15]])
    b = np.array([2.0, 2.0 + 1e-15])
    assert solve(a, b).tobytes() == np.linalg.solve(a, b).tobytes()


@pytest.mark.parametrize("b", [np.ones(3), np.ones((3, 2))])
def test_a_singular_system_raises_linalgerror_without_a_warning(b):
    a = np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(np.linalg.LinAlgError):
            np.linalg.solve(a, b)
        with pytest.raises(np.linalg.LinAlgError):
            solve(a, b)


def test_non_finite_operands_behave_as_np_linalg_solve():
    a = np.eye(3)
    for bad_a, bad_b in ((a, np.array([1.0, np.nan, 0.0])), (np.where(np.eye(3) > 0, np.inf, 0.0), np.ones(3)),
                         (np.array([[np.nan, 0, 0], [0, 1, 0], [0, 0, 1.0]]), np.ones(3))):
        try:
            want = np.linalg.solve(bad_a, bad_b)
        except np.linalg.LinAlgError:
            with pytest.raises(np.linalg.LinAlgError):
                solve(bad_a, bad_b)
        else:
            got = solve(bad_a, bad_b)
            assert got.tobytes() == want.tobytes()


@pytest.mark.parametrize("n", [1, 2, 4, 7, 11])
def test_symmetric_from_upper_is_the_triu_expression_bit_for_bit(n):
    rng = np.random.default_rng(100 + n)
    for _ in range(20):
        m = rng.standard_normal((n, n))
        m[rng.random((n, n)) < 0.2] = -0.0   # signed zeros: the expression turns every -0.0 into +0.0
        if n > 2:
            m[0, 2] = np.nan
        got, want = symmetric_from_upper(m), np.triu(m) + np.triu(m, 1).T
        assert got.tobytes() == want.tobytes()
        assert np.array_equal(got, got.T, equal_nan=True)
    before = m.copy()
    symmetric_from_upper(m)
    assert m.tobytes() == before.tobytes()   # the argument is not touched
