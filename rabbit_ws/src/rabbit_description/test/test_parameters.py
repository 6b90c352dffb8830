"""Bad parameter files are refused with the file and the field named."""
import copy

import pytest
import yaml

from rabbit_description.errors import ModelError, ParameterError
from rabbit_description.model import RabbitModel
from rabbit_description.parameters import default_parameter_file, load_parameters


def _doc():
    return yaml.safe_load(default_parameter_file().read_text())


def test_every_value_has_a_source():
    p = load_parameters()
    assert len(p.sources) >= 30
    assert all(s.strip() for s in p.sources.values())


def test_reflected_rotor_inertia_is_0p83():
    assert load_parameters().reflected_rotor_inertia_kgm2 == pytest.approx(0.83)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ParameterError, match="nope.yaml: parameter file not found"):
        load_parameters(tmp_path / "nope.yaml")


def test_invalid_yaml_names_file_and_line(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("links:\n  torso: [1, 2\n")
    with pytest.raises(ParameterError, match=r"bad.yaml: not valid YAML at line"):
        load_parameters(f)


@pytest.mark.parametrize("mutate, field", [
    (lambda d: d["links"]["femur"].pop("mass_kg"), "links.femur.mass_kg"),
    (lambda d: d["links"]["tibia"]["length_m"].update(value="long"), "links.tibia.length_m.value"),
    (lambda d: d["links"]["torso"]["inertia_kgm2"].update(value=-1.0), "links.torso.inertia_kgm2.value"),
    (lambda d: d["actuators"]["gear_ratio"].update(value=float("nan")), "actuators.gear_ratio.value"),
    (lambda d: d["sensors"]["joint_encoder_counts_per_rev"].update(value=8192.5), "sensors.joint_encoder_counts_per_rev"),
    (lambda d: d["ground"]["friction_coefficient"].pop("source"), "ground.friction_coefficient"),
    (lambda d: d["joint_limits"]["knee_min_rad"].update(value=3.0), "joint_limits.knee_min_rad"),
    (lambda d: d.pop("sensors"), "sensors"),
])
def test_bad_field_is_named(tmp_path, mutate, field):
    d = copy.deepcopy(_doc())
    mutate(d)
    f = tmp_path / "params.yaml"
    f.write_text(yaml.safe_dump(d))
    with pytest.raises(ParameterError) as err:
        load_parameters(f)
    assert str(f) in str(err.value) and field in str(err.value)


def test_malformed_urdf_names_the_file(tmp_path):
    f = tmp_path / "broken.urdf"
    f.write_text("<robot name='rabbit'><link name='a'></robot>")
    with pytest.raises(ModelError, match="broken.urdf"):
        RabbitModel(urdf_path=f)


def test_urdf_with_wrong_joints_is_refused(tmp_path):
    f = tmp_path / "other.urdf"
    f.write_text("<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='revolute'>"
                 "<parent link='a'/><child link='b'/><axis xyz='0 1 0'/><limit lower='-1' upper='1' effort='1' velocity='1'/>"
                 "</joint></robot>")
    with pytest.raises(ModelError, match=r"other.urdf: joints are \('j',\)"):
        RabbitModel(urdf_path=f)


def test_perturbed_parameters_change_the_fingerprint():
    p = load_parameters()
    q = p.perturbed(mass_scale={"torso": 1.2}, torso_extra_mass_kg=10.0)
    assert q.fingerprint() != p.fingerprint()
    assert q.total_mass_kg == pytest.approx(32.0 + 12.0 * 0.2 + 10.0)
    assert p.perturbed().fingerprint() == p.fingerprint()
    with pytest.raises(ParameterError, match="unknown link 'foot'"):
        p.perturbed(mass_scale={"foot": 2.0})
