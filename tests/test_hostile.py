"""Hostile input to the control nodes (issue 12): bounded cycle windows, no input crashes a node.

The node shells are driven in-process: each node is built on its own rclpy Context and its
callbacks are called directly with message objects (fast, deterministic); what it publishes
is captured by replacing its publishers' ``publish``.
"""
from __future__ import annotations

import math
import time

import pytest
import rclpy
from hypothesis import HealthCheck, given, settings, strategies as st
from rabbit_msgs.msg import ContactState, GaitPhase, HybridState, RawSensors
from rabbit_msgs.srv import SwitchGait
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from rabbit_description.urdf import JOINT_NAMES
from rabbit_runtime import topics
from rabbit_runtime.cycles import default_clock

CLOCK = default_clock()
U64 = 2 ** 64 - 1
FUZZ = settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
COUNTS: dict = {}


SHARED: dict = {}


@pytest.fixture(scope="module")
def ctx():
    c = rclpy.Context()
    rclpy.init(context=c)
    yield c
    for node in SHARED.values():
        node.destroy_node()
    rclpy.try_shutdown(context=c)
    for node, n in COUNTS.items():
        print(f"fuzz: {n} inputs to {node}")


class Capture:
    def __init__(self):
        self.msgs = []

    def publish(self, msg):
        import copy
        self.msgs.append(copy.deepcopy(msg))


def _capture(node, *names):
    caps = []
    for n in names:
        cap = Capture()
        setattr(node, n, cap)
        caps.append(cap)
    return caps


def _stamp(header, cycle):
    CLOCK.set_stamp(header, cycle)


def _cycle_msg(cls, cycle, **fields):
    """A ``cls`` for sample ``cycle`` (stamp clamped where a wild cycle would overflow the Time)."""
    m = cls()
    m.cycle = cycle
    _stamp(m.header, min(cycle, 10 ** 9))
    for k, v in fields.items():
        setattr(m, k, v)
    return m


def sensors(cycle, **kw):
    return _cycle_msg(RawSensors, cycle, **kw)


def joints(cycle, pos=None, vel=None):
    m = JointState()
    _stamp(m.header, cycle)
    m.name = list(JOINT_NAMES)
    m.position = list(pos if pos is not None else [0.0, 0.8, 0.0, 0.2, 0.3, -0.2, 0.3])
    m.velocity = list(vel if vel is not None else [0.0] * 7)
    return m


def phase(cycle, ph=GaitPhase.PHASE_SINGLE_LEFT):
    return _cycle_msg(GaitPhase, cycle, phase=ph)


def state(cycle, stance=HybridState.LEG_LEFT):
    return _cycle_msg(HybridState, cycle, stance_leg=stance, q=[0.0, 0.8, 0.0, 0.2, 0.3, -0.2, 0.3], valid=True)


def contacts(cycle, c=(True, False)):
    return _cycle_msg(ContactState, cycle, contact=list(c), raw=list(c))


def _node(cls, ctx, **params):
    from rclpy.parameter import Parameter
    overrides = [Parameter(k, value=v) for k, v in params.items()]
    return cls(context=ctx, parameter_overrides=overrides)


# ------------------------------------------------------------------ bounded cycle windows


def test_far_future_sensor_sample_does_not_make_the_driver_drop_every_real_sample(ctx):
    from rabbit_control.nodes.encoder_driver import EncoderDriverNode
    node = _node(EncoderDriverNode, ctx)
    js, cs = _capture(node, "pub_joints", "pub_contacts")
    try:
        for k in range(5):
            node.on_sensors(sensors(k))
        node.on_sensors(sensors(10 ** 12))
        node.on_sensors(sensors(U64))
        for k in range(5, 10):
            node.on_sensors(sensors(k))
        assert [c.cycle for c in cs.msgs] == list(range(10))
        assert node.supervisor.rejected == 2
        assert topics.absolute.HW_SENSORS in node.diag.last_error and "cycle" in node.diag.last_error
        assert str(U64) in node.diag.last_error
        assert node.diag.counters[f"rejected:{topics.absolute.HW_SENSORS}"] == 2
        # one sample ahead of the loop and one behind it: rejected, counted, "now" unchanged
        node.on_sensors(sensors(12))
        node.on_sensors(sensors(3))
        node.on_sensors(sensors(10))
        assert [c.cycle for c in cs.msgs][-1] == 10 and node.supervisor.rejected == 4
    finally:
        node.destroy_node()


def test_one_gait_phase_with_a_huge_cycle_does_not_freeze_the_stance_leg(ctx):
    from rabbit_control.nodes.estimator import EstimatorNode
    node = _node(EstimatorNode, ctx)
    (out,) = _capture(node, "pub")
    try:
        node.on_joints(joints(0))
        node.on_phase(phase(0, GaitPhase.PHASE_SINGLE_LEFT))
        node.on_joints(joints(1))
        node.on_phase(phase(U64, GaitPhase.PHASE_SINGLE_LEFT))      # wild
        node.on_phase(phase(1, GaitPhase.PHASE_SINGLE_RIGHT))       # the real switch
        node.on_joints(joints(2))
        assert [m.cycle for m in out.msgs] == [0, 1, 2]
        assert out.msgs[-1].stance_leg == HybridState.LEG_RIGHT
        assert f"{topics.absolute.PHASE} cycle={U64}" in node.diag.last_error
    finally:
        node.destroy_node()


@pytest.mark.parametrize("which", ["hzd_controller", "leg_commutation"])
def test_a_future_input_pair_does_not_stall_the_joined_loop(ctx, which):
    if which == "hzd_controller":
        from rabbit_control.nodes.hzd_controller import HzdControllerNode as cls
        pair = (("state", state), ("phase", phase))
        pub = "pub_cmd"
    else:
        from rabbit_control.nodes.leg_commutation import LegCommutationNode as cls
        pair = (("state", state), ("contacts", contacts))
        pub = "pub"
    node = _node(cls, ctx)
    (out,) = _capture(node, pub)
    try:
        def feed(k):
            for name, make in pair:
                node._add(name, make(k))
        feed(0)
        feed(1)
        feed(10 ** 9)
        for k in range(2, 6):
            feed(k)
        assert [m.cycle for m in out.msgs] == list(range(6))
        assert node.supervisor.rejected == 2 and "cycle=1000000000" in node.diag.last_error
    finally:
        node.destroy_node()


def test_a_node_with_inputs_it_cannot_join_reports_that_it_is_starved(ctx):
    from rabbit_control.nodes.hzd_controller import HzdControllerNode
    node = _node(HzdControllerNode, ctx)
    _capture(node, "pub_cmd")
    try:
        node._add("state", state(0))
        node._add("phase", phase(0))
        node._add("state", state(1))     # phase 1 never comes
        node.supervisor.check()
        node.supervisor.check()          # nothing acted on since the previous check
        assert "starved" in node.diag.counters
        assert f"waits for {topics.absolute.PHASE}" in node.diag.last_error and "cycle 1" in node.diag.last_error
    finally:
        node.destroy_node()


def test_a_foreign_publisher_on_a_control_topic_is_reported_in_lockstep(ctx):
    from rabbit_control.nodes.encoder_driver import EncoderDriverNode
    node = _node(EncoderDriverNode, ctx)
    a = rclpy.create_node("graph_bridge", context=ctx)
    b = rclpy.create_node("intruder", context=ctx)
    try:
        a.create_publisher(RawSensors, topics.HW_SENSORS, 10)
        node.supervisor.check()
        assert "foreign_publishers" not in node.diag.counters
        b.create_publisher(RawSensors, topics.HW_SENSORS, 10)
        t0 = time.monotonic()
        while "foreign_publishers" not in node.diag.counters and time.monotonic() < t0 + 5:
            node.supervisor.check()
            time.sleep(0.05)
        assert "foreign_publishers" in node.diag.counters
        assert f"{topics.absolute.HW_SENSORS}: 2 publishers" in node.diag.last_error
    finally:
        a.destroy_node()
        b.destroy_node()
        node.destroy_node()


# ------------------------------------------------------------------ no input crashes a node

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
floats = st.one_of(st.floats(width=64), st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0]))
i32 = st.integers(-2 ** 31, 2 ** 31 - 1)
cycles = st.one_of(st.integers(0, U64), st.sampled_from([0, 1, 2, 2 ** 63, U64, U64 - 1]))
texts = st.one_of(st.text(max_size=50), st.sampled_from(["", " ", "/", ".", "..", "/tmp", "walk_0p75", "x" * 5000,
                                                         "a/b/c.yaml", "\x00", "start", "stop", "START ", "/dev/null",
                                                         "../gaits", "walk_0p75.yaml", "~", "é" * 300]))


def _shared(cls, ctx, *pubs):
    """One node per class for a whole fuzz run (building one costs ~0.3 s): its state carries from
    one example to the next -- every example starts where the previous hostile inputs left it."""
    if cls not in SHARED:
        node = _node(cls, ctx)
        node._caps = _capture(node, *pubs)
        SHARED[cls] = node
    return SHARED[cls]


def _count(node_name, n=1):
    COUNTS[node_name] = COUNTS.get(node_name, 0) + n


@given(data=st.data())
@FUZZ
def test_fuzz_encoder_driver(ctx, data):
    from rabbit_control.nodes.encoder_driver import EncoderDriverNode
    node = _shared(EncoderDriverNode, ctx, "pub_joints", "pub_contacts")
    (_, cs) = node._caps
    if True:
        for _ in range(data.draw(st.integers(1, 5))):
            m = sensors(data.draw(cycles), joint_counts=data.draw(st.lists(i32, min_size=4, max_size=4)),
                        motor_counts=data.draw(st.lists(i32, min_size=4, max_size=4)), torso_counts=data.draw(i32),
                        boom_surge_counts=data.draw(i32), boom_pitch_counts=data.draw(i32),
                        contact=data.draw(st.lists(st.booleans(), min_size=2, max_size=2)))
            rejected = node.supervisor.rejected
            node.on_sensors(m)
            _count("encoder_driver")
            if node.supervisor.rejected > rejected:
                assert topics.absolute.HW_SENSORS in node.diag.last_error and f"cycle={m.cycle}" in node.diag.last_error
        nxt = 0 if node.supervisor.window.now is None else node.supervisor.window.now + 1
        n = len(cs.msgs)
        node.on_sensors(sensors(nxt))
        assert len(cs.msgs) > n and cs.msgs[-1].cycle == nxt


@given(data=st.data())
@FUZZ
def test_fuzz_estimator(ctx, data):
    from rabbit_control.nodes.estimator import EstimatorNode
    node = _shared(EstimatorNode, ctx, "pub")
    (out,) = node._caps
    if True:
        for _ in range(data.draw(st.integers(1, 5))):
            if data.draw(st.booleans()):
                c = data.draw(st.integers(0, 2 ** 31 - 1))
                n = data.draw(st.integers(0, 9))
                m = joints(min(c, 10 ** 12), data.draw(st.lists(floats, min_size=n, max_size=n)),
                           data.draw(st.lists(floats, min_size=7, max_size=7)))
                if data.draw(st.booleans()):
                    m.name = data.draw(st.lists(texts, max_size=8))
                node.on_joints(m)
            else:
                m = phase(data.draw(cycles), data.draw(st.integers(0, 255)))
                node.on_phase(m)
            _count("estimator")
        # the next valid sample is served once its phase is in
        nxt = 0 if node.supervisor.window.now is None else node.supervisor.window.now + 1
        n = len(out.msgs)
        node.on_joints(joints(nxt))
        if nxt:
            node.on_phase(phase(nxt - 1))
        assert len(out.msgs) > n and out.msgs[-1].cycle == nxt


def _fuzz_state(data, c):
    m = state(c, data.draw(st.integers(0, 255)))
    m.q = data.draw(st.lists(floats, min_size=7, max_size=7))
    m.v = data.draw(st.lists(floats, min_size=7, max_size=7))
    m.theta, m.theta_dot, m.sigma = data.draw(floats), data.draw(floats), data.draw(floats)
    m.valid = data.draw(st.booleans())
    return m


@given(data=st.data())
@FUZZ
def test_fuzz_leg_commutation(ctx, data):
    from rabbit_control.nodes.leg_commutation import LegCommutationNode
    node = _shared(LegCommutationNode, ctx, "pub")
    (out,) = node._caps
    if True:
        for _ in range(data.draw(st.integers(1, 6))):
            kind = data.draw(st.sampled_from(["state", "contacts", "walk", "gait", "pair"]))
            c = data.draw(cycles)
            if kind == "state":
                node._add("state", _fuzz_state(data, c))
            elif kind == "contacts":
                node._add("contacts", contacts(c, data.draw(st.lists(st.booleans(), min_size=2, max_size=2))))
            elif kind == "walk":
                node.on_walk_command(String(data=data.draw(texts)))
            elif kind == "gait":
                node.on_gait_command(String(data=data.draw(texts)))
            else:
                node._add("state", _fuzz_state(data, c))
                node._add("contacts", contacts(c))
            _count("leg_commutation")
        nxt = 0 if node.supervisor.window.now is None else node.supervisor.window.now + 1
        n = len(out.msgs)
        node._add("state", state(nxt))
        node._add("contacts", contacts(nxt))
        assert len(out.msgs) > n and out.msgs[-1].cycle == nxt


def test_leg_commutation_survives_a_rejected_then_an_accepted_walk_command(ctx):
    from rabbit_control.nodes.leg_commutation import LegCommutationNode
    node = _node(LegCommutationNode, ctx)
    try:
        node.on_walk_command(String(data="jump"))
        node.on_walk_command(String(data="start"))
        node.on_walk_command(String(data="jump"))
        node.on_walk_command(String(data="stop"))
        assert f"{topics.absolute.WALK_COMMAND} data='jump'" in node.diag.last_error
    finally:
        node.destroy_node()


@given(data=st.data())
@FUZZ
def test_fuzz_hzd_controller(ctx, data):
    from rabbit_control.nodes.hzd_controller import HzdControllerNode
    node = _shared(HzdControllerNode, ctx, "pub_cmd", "pub_status", "pub_gait")
    (out,) = node._caps[:1]
    if True:
        for _ in range(data.draw(st.integers(1, 6))):
            kind = data.draw(st.sampled_from(["state", "phase", "switch", "pair"]))
            c = data.draw(cycles)
            if kind == "state":
                node._add("state", _fuzz_state(data, c))
            elif kind == "phase":
                node._add("phase", phase(c, data.draw(st.integers(0, 255))))
            elif kind == "switch":
                res = node.on_switch_gait(SwitchGait.Request(gait=data.draw(texts)), SwitchGait.Response())
                assert res.message and "\n" not in res.message.strip()
            else:
                node._add("state", _fuzz_state(data, c))
                node._add("phase", phase(c, data.draw(st.integers(0, 255))))
            _count("hzd_controller")
        nxt = 0 if node.supervisor.window.now is None else node.supervisor.window.now + 1
        n = len(out.msgs)
        node._add("state", state(nxt))
        node._add("phase", phase(nxt))
        assert len(out.msgs) > n and out.msgs[-1].cycle == nxt


@pytest.mark.parametrize("gait", ["", "   ", "/tmp", ".", "/nonexistent/x.yaml", "x" * 5000, "\x00"])
def test_switch_gait_refuses_bad_names_with_one_line(ctx, gait):
    from rabbit_control.nodes.hzd_controller import HzdControllerNode
    node = _node(HzdControllerNode, ctx)
    try:
        res = node.on_switch_gait(SwitchGait.Request(gait=gait), SwitchGait.Response())
        assert not res.accepted and res.message and "\n" not in res.message
        assert "Error:" not in res.message   # a GaitError's text, not an unexpected exception's
    finally:
        node.destroy_node()


# ------------------------------------------------------------------ gait names and paths


def _gait_error(arg):
    from rabbit_control.errors import GaitError
    from rabbit_control.hzd.gait import library_gait_path, load_gait
    with pytest.raises(GaitError) as exc:
        load_gait(library_gait_path(arg))
    text = str(exc.value)
    assert "\n" not in text and text
    return text


def test_gait_paths_give_one_clear_line(tmp_path):
    assert "is a directory" in _gait_error(str(tmp_path))
    assert "empty" in _gait_error("")
    assert "not found" in _gait_error(str(tmp_path / "missing.yaml"))
    assert "no gait named" in _gait_error("no_such_gait")
    assert "characters" in _gait_error("x" * 5000)
    bad = tmp_path / "bad.yaml"
    bad.write_text("schema: rabbit_gait/1\nname: [unclosed\nalpha: 1\n")
    text = _gait_error(str(bad))
    assert text.startswith(f"{bad}:") and "not valid YAML" in text and (f"{bad}:2:" in text or f"{bad}:3:" in text)


def test_rabbit_walk_with_a_gait_directory_prints_one_line(tmp_path):
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-m", "rabbit_control.cli", "walk", "--gait", str(tmp_path), "--steps", "1",
                        "--log-dir", str(tmp_path / "logs")], capture_output=True, text=True, timeout=120)
    assert r.returncode != 0
    assert "Traceback" not in r.stderr and "is a directory" in r.stderr
    assert len([ln for ln in r.stderr.splitlines() if ln.strip()]) == 1, r.stderr
