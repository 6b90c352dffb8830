"""The shipped gait library: each gait, re-analysed from its file on the nominal model,
meets every constraint it was designed to, and the library limits themselves."""
import numpy as np
import pytest

from rabbit_control.hzd.analysis import VERIFY_GRID, analyze_gait
from rabbit_control.hzd.design import DesignSpec, violations
from rabbit_control.hzd.gait import library_gait_path, load_gait
from rabbit_control.hzd.library import LIBRARY, LIBRARY_LIMITS, library_spec

NAMES = [e.name for e in LIBRARY]


@pytest.fixture(scope="module", params=NAMES)
def shipped(request, rabbit):
    gait = load_gait(library_gait_path(request.param), model=rabbit)   # refuses a gait that is not what it says
    return request.param, gait, analyze_gait(gait, rabbit, n_grid=VERIFY_GRID)


def test_shipped_gait_meets_every_design_constraint_when_reanalysed(rabbit, shipped):
    name, gait, analysis = shipped
    spec = DesignSpec.from_mapping(gait.design, where=name)
    # checked on a grid finer than the design's: 1e-4 in the scaled units (0.01 N of force, 1 um of clearance)
    assert violations(spec, analysis, rabbit.params, tolerance=1e-4) == {}


def test_shipped_gait_was_designed_to_the_library_specification(shipped):
    name, gait, _ = shipped
    entry = next(e for e in LIBRARY if e.name == name)
    assert DesignSpec.from_mapping(gait.design) == library_spec(entry)


def test_shipped_gait_is_robustly_feasible_for_a_tracking_controller(rabbit, shipped):
    """The library limits, restated in physical units."""
    name, _, a = shipped
    assert a.exists and a.stable
    assert a.delta_zero_sq <= LIBRARY_LIMITS["delta_sq_range"][1] + 1e-6
    assert a.min_normal_force_n >= LIBRARY_LIMITS["min_normal_force_n"] - 0.1           # [N]
    assert a.max_friction_ratio <= 0.5 + 1e-4                                          # mu 0.6 less 0.1
    assert a.peak_torque_nm <= 100.0                                                   # [N m]
    assert a.figures()["impact_friction_ratio"] <= 0.5 + 1e-6
    assert a.figures()["min_mid_step_clearance_m"] >= 0.04 - 1e-4                     # [m]
    interior = (a.s > 0) & (a.s < 1)
    assert np.all(a.swing_foot_height_m[interior] > 0)                                 # never scuffs
    assert np.min(a.hd[[1, 3]]) >= rabbit.params.knee_min_rad + 0.05 - 1e-4            # no hyperextension
    assert np.max(a.hd[[1, 3]]) <= rabbit.params.knee_max_rad
    assert np.all(a.theta_dot > 0)                                                     # theta monotonic


def test_library_names_say_the_speed_and_the_seed_gait_has_the_seed_step_length(shipped):
    name, gait, a = shipped
    assert a.speed_mps == pytest.approx(float(name.split("_")[1].replace("p", ".")), abs=1e-6)
    if name == "walk_0p75":
        assert a.step_length_m == pytest.approx(0.39, abs=1e-6)
        assert a.step_period_s == pytest.approx(0.52, abs=1e-5)   # seed: about 0.52 s a step
