"""Gait files: exact round trip; refused when designed on another model, when Z is not
impact invariant or the swing foot misses the ground, or when the figures do not match."""

import numpy as np
import pytest
import yaml

from rabbit_description.model import RabbitModel
from rabbit_control.errors import GaitError
from rabbit_control.hzd.gait import library_gait_path, load_gait


@pytest.fixture
def doc():
    return yaml.safe_load(library_gait_path("walk_0p75").read_text())


def write(tmp_path, doc, name="g.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(doc, sort_keys=False))
    return p


def test_saved_gait_loads_back_identically_and_passes_verification(tmp_path, rabbit, gait):
    p = tmp_path / "copy.yaml"
    gait.save(p)
    back = load_gait(p, model=rabbit)
    np.testing.assert_array_equal(back.alpha, gait.alpha)
    assert (back.theta_plus, back.theta_minus) == (gait.theta_plus, gait.theta_minus)
    assert back.figures == gait.figures and back.design == gait.design


def test_gait_designed_on_another_model_is_refused(tmp_path, doc):
    heavy = RabbitModel(RabbitModel().params.perturbed(torso_extra_mass_kg=10.0))
    with pytest.raises(GaitError, match="fingerprint"):
        load_gait(write(tmp_path, doc), model=heavy)


def test_figures_that_do_not_match_a_reanalysis_are_refused(tmp_path, rabbit, doc):
    doc["figures"]["speed_mps"] = 0.80
    doc["figures"]["stable"] = False
    with pytest.raises(GaitError, match=r"speed_mps.*0\.8 in the file, 0\.75.*re-analysis") as err:
        load_gait(write(tmp_path, doc), model=rabbit)
    assert "stable" in str(err.value)


def test_missing_figure_is_refused(tmp_path, rabbit, doc):
    del doc["figures"]["delta_zero_sq"]
    with pytest.raises(GaitError, match="figure 'delta_zero_sq' is missing"):
        load_gait(write(tmp_path, doc), model=rabbit)


def test_coefficients_breaking_impact_invariance_are_refused(tmp_path, rabbit, doc):
    doc["alpha_rad"]["swing_knee"][1] += 0.05
    with pytest.raises(GaitError, match="not impact invariant: alpha_1"):
        load_gait(write(tmp_path, doc), model=rabbit)


def test_swing_foot_off_the_ground_at_impact_is_refused(tmp_path, rabbit, doc):
    doc["theta_minus_rad"] += 0.01
    with pytest.raises(GaitError, match="swing foot is .* from the ground at theta_minus"):
        load_gait(write(tmp_path, doc), model=rabbit)


def test_structural_errors_name_the_field(tmp_path, doc):
    doc["alpha_rad"]["stance_knee"] = doc["alpha_rad"]["stance_knee"][:-1]
    with pytest.raises(GaitError, match="alpha_rad.stance_knee"):
        load_gait(write(tmp_path, doc))
