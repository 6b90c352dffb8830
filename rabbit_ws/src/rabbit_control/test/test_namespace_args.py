"""How a namespaced graph is started (`rabbit walk --namespace NS`), and read back (issue #15 item 6)."""
import argparse

import pytest

from rabbit_control.graph.bringup import parse_params_text, params_file_text
from rabbit_control.graph.processes import ros_args

PARAMS = {"sim_bridge": {"mode": "lockstep"}, "estimator": {"use_sim_time": True}}


def test_every_process_gets_the_namespace_rule_and_none_in_the_default_one():
    assert ros_args("sim_bridge", params_file="p.yaml") == ["--ros-args", "-r", "__node:=sim_bridge",
                                                            "--params-file", "p.yaml"]
    assert ros_args("sim_bridge", params_file="p.yaml", namespace="/") == ros_args("sim_bridge", params_file="p.yaml")
    assert ros_args(None, params_file="p.yaml", namespace="/robot1") == ["--ros-args", "-r", "__ns:=/robot1",
                                                                         "--params-file", "p.yaml"]


def test_the_params_file_keys_are_fully_qualified_in_a_namespace_and_read_back_by_node():
    default = params_file_text(PARAMS)
    assert "\nsim_bridge:\n" in default and "/sim_bridge" not in default   # unchanged in "/"
    assert params_file_text(PARAMS, "/") == default
    text = params_file_text(PARAMS, "/robot1")
    assert "\n/robot1/sim_bridge:\n" in text and "\n/robot1/estimator:\n" in text   # rcl matches these to /robot1/...
    assert parse_params_text(text, "t") == parse_params_text(default, "t") == PARAMS


def test_walk_namespace_option_is_checked_before_anything_starts():
    from rabbit_control.graph.cli import register
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    assert parser.parse_args(["walk", "--namespace", "robot1/"]).namespace == "/robot1"
    assert parser.parse_args(["walk"]).namespace == "/"
    with pytest.raises(SystemExit):
        parser.parse_args(["walk", "--namespace", "/1robot"])


def test_graph_tools_take_a_namespace():
    from rabbit_control.tools.cli import register
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    assert parser.parse_args(["cmd", "start", "--namespace", "/robot1"]).namespace == "/robot1"
    assert parser.parse_args(["topic", "echo", "rabbit/phase", "--namespace", "/robot2"]).namespace == "/robot2"
    assert parser.parse_args(["topic", "list"]).namespace == "/"
