"""setting() and NodeSpec: one declaration from the command line to the cores (no rclpy here)."""
from dataclasses import dataclass
from typing import Optional

import pytest

from rabbit_description.errors import ParameterError
from rabbit_runtime.common import NodeCommonConfig, node_spec
from rabbit_runtime.cycles import CycleClock, default_clock
from rabbit_runtime.settings import check_node_parameters, field_specs, setting, validate_config, values_of


@dataclass(frozen=True)
class Demo:
    gain_nm_rad: float = setting(2.0, "N m/rad", "a gain", lo=0.0, hi=10.0)
    limit_nm: Optional[float] = setting(None, "N m", "a limit; unset = the file's", lo=1.0, hi=100.0,
                                        optional=True, kind="float")
    posture_rad: Optional[tuple] = setting(None, "rad", "four angles; unset = derived", length=4, lo=-3.2, hi=3.2,
                                           optional=True)
    law: str = setting("pd", "-", "the law", choices=("pd", "iol"))
    on: bool = setting(True, "bool", "a switch")
    count: int = setting(3, "samples", "a count", lo=1, hi=9, integer=True)

    def __post_init__(self):
        validate_config(self)


SPEC = node_spec("demo_node", Demo)


def test_each_field_has_its_parameter_type_even_when_unset():
    kinds = {fs.name: fs.kind for fs in field_specs(Demo)}
    assert kinds == {"gain_nm_rad": "float", "limit_nm": "float", "posture_rad": "float[]", "law": "str",
                     "on": "bool", "count": "int"}
    assert {fs.name: fs.default for fs in field_specs(Demo)}["limit_nm"] is None


def test_a_spec_builds_the_configs_and_an_unset_field_can_be_set():
    built = SPEC.build({"limit_nm": 50, "posture_rad": [0, 0.1, 0.2, 0.3], "mode": "realtime"})
    d = built[Demo]
    assert d.limit_nm == 50.0 and isinstance(d.limit_nm, float)      # an int given for a float is a float
    assert d.posture_rad == (0.0, 0.1, 0.2, 0.3)
    assert built[NodeCommonConfig].mode == "realtime" and not built[NodeCommonConfig].lockstep
    assert SPEC.build({})[Demo].limit_nm is None


@pytest.mark.parametrize("values, words", [
    ({"gian_nm_rad": 1.0}, ["'gian_nm_rad'", "did you mean 'gain_nm_rad'"]),
    ({"gain_nm_rad": "high"}, ["gain_nm_rad", "float"]),
    ({"gain_nm_rad": 11.0}, ["Demo.gain_nm_rad", "outside its valid range", "[0.0, 10.0]"]),
    ({"law": "lqr"}, ["Demo.law", "'lqr'", "pd", "iol"]),
    ({"on": 1}, ["on", "bool"]),
    ({"count": 2.5}, ["count", "int"]),
    ({"posture_rad": [0.0, 1.0]}, ["posture_rad", "4 numbers"]),
    ({"mode": "fast"}, ["NodeCommonConfig.mode", "lockstep", "realtime"]),
])
def test_a_bad_value_or_name_is_refused_with_one_line_naming_it(values, words):
    with pytest.raises(ParameterError) as e:
        SPEC.build(values, "params file x.yaml")
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("params file x.yaml")
    for w in words:
        assert w in msg, msg


def test_a_node_keyed_parameter_set_is_checked_node_by_node():
    specs = {"demo_node": SPEC}
    check_node_parameters(specs, {"demo_node": {"count": 4}})
    with pytest.raises(ParameterError, match="unknown node 'dmeo_node'"):
        check_node_parameters(specs, {"dmeo_node": {}})


def test_values_round_trip_through_the_parameter_form():
    d = Demo(limit_nm=20.0, posture_rad=(0.0, 0.0, 0.5, 0.5))
    assert SPEC.build(values_of(d))[Demo] == d
    assert "limit_nm" not in values_of(Demo())     # unset stays unset


def test_every_node_of_the_graph_has_a_consistent_spec():
    from rabbit_control.nodes.specs import graph_specs
    for name, spec in graph_specs().items():
        fields = spec.fields()                      # raises on a name declared twice
        assert len({f.name for f in fields}) == len(fields), name
        spec.build({})                              # every default is valid


def test_the_cycle_clock_takes_its_period_from_the_parameter_file():
    from rabbit_description.parameters import load_parameters
    p = load_parameters()
    clock = default_clock()
    assert clock.period_ns == round(p.sample_period_s * 1e9) == 1_500_000   # seed: 1.5 ms
    assert clock.time(667) == (1, 500_000) and clock.cycle_of_ns(clock.time_ns(123456)) == 123456
    assert clock.cycle_at_s(0.3) == 200
    with pytest.raises(ValueError):
        CycleClock(0)
