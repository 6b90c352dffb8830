"""A node's spec as ROS 2 parameters (rclpy in this process; nothing spins)."""
from dataclasses import dataclass
from typing import Optional

import pytest
import rclpy
from rclpy.parameter import Parameter

from rabbit_description.errors import ParameterError
from rabbit_runtime.common import node_spec
from rabbit_runtime.node import RabbitNode
from rabbit_runtime.params import check_overrides, read_parameter
from rabbit_runtime.settings import setting, validate_config


@dataclass(frozen=True)
class Demo:
    gain_nm_rad: float = setting(2.0, "N m/rad", "a gain", lo=0.0, hi=10.0)
    limit_nm: Optional[float] = setting(None, "N m", "unset = the file's", lo=1.0, hi=100.0, optional=True,
                                        kind="float")
    names: tuple = setting((), "-", "a list, empty by default", kind="str[]", length=0)

    def __post_init__(self):
        validate_config(self)


class DemoNode(RabbitNode):
    SPEC = node_spec("demo_node", Demo)

    def __init__(self, **kw):
        super().__init__(self.SPEC, **kw)


@pytest.fixture
def context():
    ctx = rclpy.Context()
    yield ctx
    rclpy.try_shutdown(context=ctx)


def _node(context, *ros_args):
    rclpy.init(context=context, args=["demo", "--ros-args", *ros_args])
    return DemoNode(context=context)


def test_defaults_and_typed_unset(context):
    n = _node(context)
    try:
        assert n.config(Demo) == Demo()
        assert n.get_parameter("gain_nm_rad").type_ == Parameter.Type.DOUBLE
        assert read_parameter(n, "limit_nm") is None               # declared, typed, unset
        assert n.describe_parameter("limit_nm").type == Parameter.Type.DOUBLE.value
        assert "[N m]" in n.describe_parameter("limit_nm").description
        assert n.cycles.period_ns == 1_500_000 and n.lockstep
    finally:
        n.destroy_node()


def test_an_unset_parameter_is_set_from_the_command_line(context):
    n = _node(context, "-p", "limit_nm:=42.0", "-p", "names:=[a, b]", "-p", "mode:=realtime")
    try:
        assert n.config(Demo).limit_nm == 42.0 and n.config(Demo).names == ("a", "b")
        assert not n.lockstep and n.qos.depth == 1
    finally:
        n.destroy_node()


def test_a_value_out_of_range_is_refused_at_start_up(context):
    rclpy.init(context=context, args=["demo", "--ros-args", "-p", "gain_nm_rad:=12.0"])
    with pytest.raises(ParameterError, match="gain_nm_rad"):
        DemoNode(context=context)


def test_a_value_of_the_wrong_type_is_refused_at_start_up(context):
    rclpy.init(context=context, args=["demo", "--ros-args", "-p", "gain_nm_rad:=fast"])
    with pytest.raises(ParameterError, match="node 'demo_node': parameter 'gain_nm_rad'"):
        DemoNode(context=context)


def test_a_misspelled_name_is_refused(context):
    n = _node(context, "-p", "gain_nm_rda:=1.0")
    try:
        with pytest.raises(ParameterError, match="no parameter 'gain_nm_rda' .*did you mean 'gain_nm_rad'"):
            check_overrides([n])
    finally:
        n.destroy_node()
