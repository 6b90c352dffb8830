"""The optimiser (seed eq. 20) on a small problem: a nearby speed from a shipped gait."""
import dataclasses

import numpy as np
import pytest

from rabbit_control.errors import DesignError
from rabbit_control.hzd.analysis import analyze_gait
from rabbit_control.hzd.design import DesignSpec, GaitParametrisation, design_gait, initial_guess, violations
from rabbit_control.hzd.library import LIBRARY_LIMITS

SPEC = DesignSpec(speed_mps=0.72, step_length_m=0.38, name="near", n_grid=20, **LIBRARY_LIMITS)


ITERATIONS: list = []   # what on_iteration was told: (iteration, J, worst violation, analyses)


@pytest.fixture(scope="module")
def result(rabbit, gait):
    return design_gait(SPEC, rabbit, start=gait, on_iteration=lambda *a: ITERATIONS.append(a))


def test_on_iteration_is_told_each_iteration_for_the_progress_line(result):
    """`rabbit gait design` shows these on its ProgressLine (iterations of at most SPEC.max_iterations)."""
    assert [k for k, *_ in ITERATIONS] == list(range(1, len(result.history) + 1))
    assert [(J, worst) for _, J, worst, _ in ITERATIONS] == result.history
    analyses = [n for *_, n in ITERATIONS]
    assert analyses == sorted(analyses) and analyses[-1] <= result.evaluations
    assert len(ITERATIONS) <= SPEC.max_iterations


def test_design_from_a_nearby_gait_reaches_the_asked_speed_and_step_length(result):
    assert result.feasible, result.message
    a = result.analysis
    assert a.speed_mps == pytest.approx(0.72, abs=1e-5)
    assert a.step_length_m == pytest.approx(0.38, abs=1e-5)
    assert a.stable


def test_designed_gait_meets_its_constraints_and_records_its_spec(rabbit, result):
    fine = analyze_gait(result.gait, rabbit, n_grid=SPEC.n_grid)
    assert violations(SPEC, fine, rabbit.params, tolerance=1e-5) == {}
    assert DesignSpec.from_mapping(result.gait.design) == SPEC
    assert result.gait.figures == result.analysis.figures()


def test_design_from_a_perturbed_start_returns_to_the_shipped_optimum(rabbit, gait):
    """The shipped 0.75 m/s gait is a local minimum of J for its own spec: disturbed, the optimiser
    finds it again (its J to 0.1 %; the coarser grid here moves the active constraints slightly)."""
    spec = dataclasses.replace(DesignSpec.from_mapping(gait.design), n_grid=20)
    param = GaitParametrisation(rabbit, gait.degree)
    p = param.vector(gait) + np.random.default_rng(11).normal(scale=0.01, size=param.size)
    start = param.gait(p)
    assert analyze_gait(start, rabbit).cost_J > 1.02 * gait.figures["cost_J"]
    res = design_gait(spec, rabbit, start=start)
    assert res.feasible
    assert res.analysis.cost_J == pytest.approx(gait.figures["cost_J"], rel=1e-3)


def test_design_is_deterministic(rabbit, gait, result):
    again = design_gait(SPEC, rabbit, start=gait)
    np.testing.assert_array_equal(again.gait.alpha, result.gait.alpha)


def test_parametrisation_round_trips_a_gait(rabbit, gait):
    param = GaitParametrisation(rabbit, gait.degree)
    back = param.gait(param.vector(gait))
    np.testing.assert_allclose(back.alpha, gait.alpha, atol=1e-12)
    assert back.theta_plus == pytest.approx(gait.theta_plus, abs=1e-12)


def test_hand_built_guess_is_a_walking_motion_with_an_orbit(rabbit):
    param = GaitParametrisation(rabbit, 6)
    a = analyze_gait(param.gait(initial_guess(DesignSpec(speed_mps=0.75, step_length_m=0.39), rabbit)), rabbit)
    assert a.exists and a.stable
    assert a.step_length_m == pytest.approx(0.39, abs=0.03)


@pytest.mark.parametrize("bad", [dict(speed_mps=5.0), dict(speed_mps=0.7, mu=0.05), dict(speed_mps=0.7, bezier_degree=2),
                                 dict(speed_mps=0.7, step_length_m=1.5)])
def test_invalid_specification_is_refused(rabbit, bad):
    with pytest.raises(DesignError):
        design_gait(DesignSpec(**bad), rabbit)


def test_unknown_design_field_in_a_file_is_refused():
    with pytest.raises(DesignError, match="unknown design fields"):
        DesignSpec.from_mapping({"speed_mps": 0.7, "speeed": 1})
