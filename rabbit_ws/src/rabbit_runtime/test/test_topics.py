"""The graph's topic names: relative, resolved in a node's namespace (issue #15 item 6)."""
import pytest

from rabbit_runtime import topics

# The names every recording, params file and test used before the names became relative: in the
# default namespace the graph must keep them exactly.
BEFORE = {"CLOCK": "/clock", "DIAGNOSTICS": "/diagnostics",
          "HW_SENSORS": "/rabbit/hw/sensors", "HW_COMMAND": "/rabbit/hw/command",
          "SIM_JOINT_STATES": "/rabbit/sim/joint_states", "SIM_PLANT": "/rabbit/sim/plant",
          "SIM_STATUS": "/rabbit/sim/status", "SIM_PUSH": "/rabbit/sim/push", "SIM_START": "/rabbit/sim/start",
          "JOINT_STATES": "/rabbit/joint_states", "CONTACTS": "/rabbit/contacts", "STATE": "/rabbit/state",
          "PHASE": "/rabbit/phase", "HZD_STATUS": "/rabbit/hzd/status", "WALK_COMMAND": "/rabbit/cmd/walk",
          "GAIT_COMMAND": "/rabbit/cmd/gait", "SWITCH_GAIT": "/rabbit/hzd/switch_gait",
          "RECORDER_READY": "/rabbit/recorder/ready", "RECORDER_PROGRESS": "/rabbit/recorder/progress",
          "MONITOR_PROGRESS": "/rabbit/monitor/progress", "SIM_STOP": "/rabbit/sim/stop"}


def test_in_the_default_namespace_every_name_is_the_one_recordings_use():
    for key, old in BEFORE.items():
        assert topics.resolve(getattr(topics, key)) == old, key
        assert getattr(topics.absolute, key) == old, key
    assert set(topics.absolute.RECORDED) == {topics.resolve(t) for t in topics.RECORDED}
    assert topics.absolute.PER_CYCLE[0] == "/rabbit/hw/sensors" and topics.absolute.PER_CYCLE[-1] == "/rabbit/hw/command"


def test_the_graph_names_are_relative_and_diagnostics_stays_the_domains():
    for key in BEFORE:
        name = getattr(topics, key)
        assert name.startswith("/") == (key == "DIAGNOSTICS"), key
    assert set(topics.GRAPH_NAMES) == {getattr(topics, k) for k in BEFORE if k != "DIAGNOSTICS"}


@pytest.mark.parametrize("ns, expected", [("", "/"), ("/", "/"), ("robot1", "/robot1"), ("/robot1/", "/robot1"),
                                          ("/fleet/robot_2", "/fleet/robot_2")])
def test_namespace_of_normalises(ns, expected):
    assert topics.namespace_of(ns) == expected


@pytest.mark.parametrize("ns", ["/1robot", "/robot 1", "/a//b", "/robot-1", "/ß"])
def test_namespace_of_refuses_what_ros_refuses(ns):
    with pytest.raises(ValueError, match="namespace"):
        topics.namespace_of(ns)


def test_resolve_unresolve_and_local_round_trip_in_a_namespace():
    ns = "/robot1"
    assert topics.resolve(topics.HW_SENSORS, ns) == "/robot1/rabbit/hw/sensors"
    assert topics.resolve(topics.CLOCK, ns) == "/robot1/clock"
    assert topics.resolve(topics.DIAGNOSTICS, ns) == "/diagnostics"
    for name in topics.GRAPH_NAMES:
        wire = topics.resolve(name, ns)
        assert topics.in_namespace(wire, ns) and not topics.in_namespace(wire, "/robot2")
        assert topics.unresolve(wire, ns) == topics.resolve(name)          # stored as in "/"
        assert topics.local(topics.unresolve(wire, ns)) == name
    assert topics.unresolve("/diagnostics", ns) == "/diagnostics"
    assert topics.unresolve("/robot10/rabbit/phase", ns) == "/robot10/rabbit/phase"   # not a prefix match by text
    assert topics.in_namespace("/anything", "/") and not topics.in_namespace("/robot10/x", ns)
    assert topics.local("/my/topic") == "/my/topic"


def test_a_node_in_a_namespace_resolves_the_graph_names_and_follows_the_graphs_clock():
    import rclpy
    from rclpy.parameter import Parameter

    from rabbit_runtime.node import with_graph_clock
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        for ns in ("/", "/robot1"):
            node = rclpy.create_node("probe", namespace=ns, context=ctx, cli_args=with_graph_clock(),
                                     parameter_overrides=[Parameter("use_sim_time", value=True)],
                                     start_parameter_services=False, enable_rosout=False)
            try:
                for name in topics.GRAPH_NAMES:
                    assert node.resolve_topic_name(name) == topics.resolve(name, ns)
                # rclpy's time source subscribes to the absolute /clock: the remap makes it the graph's
                assert node.resolve_topic_name("/clock") == topics.resolve(topics.CLOCK, ns)
                assert [s.topic_name for s in node.subscriptions] == [topics.resolve(topics.CLOCK, ns)]
            finally:
                node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


def test_with_graph_clock_keeps_a_nodes_own_arguments():
    from rabbit_runtime.node import with_graph_clock
    assert with_graph_clock() == ["--ros-args", *topics.CLOCK_REMAP]
    assert with_graph_clock(["--ros-args", "-r", "a:=b"]) == ["--ros-args", "-r", "a:=b", *topics.CLOCK_REMAP]
