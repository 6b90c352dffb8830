"""Pulled inputs (rabbit_runtime.lean.PulledInput): an input a node takes when its trigger comes.

The controller takes /rabbit/state when /rabbit/phase comes, the commutation /rabbit/contacts
when /rabbit/state comes, the estimator /rabbit/phase with each joint-state sample: those
subscriptions are served by no executor, so the node is not woken for them. Here the pulled
input goes through the middleware for real (a publisher in the same domain, the node's own
raw subscription and codec); the trigger is called directly, as the executor would.
In lockstep the trigger must use its cycle's input whatever the timing: in at once, late
(waited for), or later than the wait (held, then taken by the next trigger or by the
supervisor's check).
"""
from __future__ import annotations

import threading
import time

import pytest
import rclpy
from rabbit_msgs.msg import GaitPhase, HybridState, MotorCommand

from rabbit_runtime import topics
from rabbit_runtime.node import PULL_WAIT_LOCKSTEP_S

from test_hostile import _capture, joints, phase, state  # noqa: E402 - the shared message builders


@pytest.fixture
def ctx(ros_domain):
    c = rclpy.Context()
    rclpy.init(context=c)
    yield c
    rclpy.try_shutdown(context=c)


def _publisher(ctx, msg_type, topic, qos):
    node = rclpy.create_node("pulled_input_source", context=ctx)
    pub = node.create_publisher(msg_type, topic, qos)
    return node, pub


def _until(pred, timeout_s=10.0):
    t0 = time.monotonic()
    while not pred():
        if time.monotonic() - t0 > timeout_s:
            raise AssertionError("timed out")
        time.sleep(0.005)


def _publish_once_waiting(inp, pub, msg):
    """Publish ``msg`` once the node waits for it (its trigger came first)."""
    _until(lambda: inp.waits >= 1)
    pub.publish(msg)


def _controller(ctx):
    from rabbit_control.nodes.hzd_controller import HzdControllerNode
    node = HzdControllerNode(context=ctx)
    (cmds,) = _capture(node, "pub_cmd")
    src, pub = _publisher(ctx, HybridState, topics.STATE, node.qos)
    _until(lambda: pub.get_subscription_count() >= 1)    # the controller's pulled subscription matched
    return node, cmds, src, pub


def _cycles(cmds):
    return [m.cycle for m in cmds.msgs]


def test_the_controller_takes_its_cycles_state_when_the_phase_comes(ctx):
    node, cmds, src, pub = _controller(ctx)
    try:
        for k in range(3):
            pub.publish(state(k))
            time.sleep(0.05)                 # in well before the trigger, as in the graph
            node._on_phase(phase(k))
        assert _cycles(cmds) == [0, 1, 2]
        assert all(m.mode in (MotorCommand.MODE_STAND, MotorCommand.MODE_WALK, MotorCommand.MODE_SAFE) for m in cmds.msgs)
        assert node._state_in.taken == 3
    finally:
        src.destroy_node()
        node.destroy_node()


def test_a_late_state_is_waited_for_and_used(ctx):
    node, cmds, src, pub = _controller(ctx)
    try:
        pub.publish(state(0))
        time.sleep(0.05)
        node._on_phase(phase(0))
        late = threading.Thread(target=_publish_once_waiting, args=(node._state_in, pub, state(1)))
        late.start()
        node._on_phase(phase(1))            # state 1 not in yet: the controller waits for it
        late.join()
        # (on a starved machine the hand-off can outlast the wait: then the check takes it; either way
        # cycle 1 is answered from state 1, never without it)
        _until(lambda: (node.supervisor.check(), _cycles(cmds))[1] == [0, 1])
        assert node._state_in.waits == 1
    finally:
        src.destroy_node()
        node.destroy_node()


def test_a_state_later_than_the_wait_holds_the_cycle_until_the_next_trigger_or_check(ctx):
    node, cmds, src, pub = _controller(ctx)
    try:
        for k in range(2):
            pub.publish(state(k))
            time.sleep(0.05)
            node._on_phase(phase(k))
        t0 = time.monotonic()
        node._on_phase(phase(2))            # state 2 never came in time: held, not answered, not guessed
        waited = time.monotonic() - t0
        assert _cycles(cmds) == [0, 1] and node._state_in.gave_up == 1
        assert PULL_WAIT_LOCKSTEP_S * 0.9 <= waited < PULL_WAIT_LOCKSTEP_S + 0.5
        pub.publish(state(2))
        time.sleep(0.05)
        node._on_phase(phase(2))            # the bridge's re-publication comes through the chain again
        assert _cycles(cmds)[:3] == [0, 1, 2]
        for k in (3, 4):                    # and on from there, the state right before its trigger (waited for)
            pub.publish(state(k))
            node._on_phase(phase(k))
        assert sorted(set(_cycles(cmds))) == [0, 1, 2, 3, 4] and node._state_in.gave_up == 1
    finally:
        src.destroy_node()
        node.destroy_node()


def test_the_supervisors_check_takes_a_held_input(ctx):
    node, cmds, src, pub = _controller(ctx)
    try:
        node._on_phase(phase(0))            # state 0 not sent: held
        assert _cycles(cmds) == []
        pub.publish(state(0))
        _until(lambda: (node.supervisor.check(), _cycles(cmds))[1] == [0])
    finally:
        src.destroy_node()
        node.destroy_node()


def test_the_estimator_takes_the_phase_with_the_next_sample(ctx):
    from rabbit_control.nodes.estimator import EstimatorNode
    node = EstimatorNode(context=ctx)
    (out,) = _capture(node, "pub")
    src, pub = _publisher(ctx, GaitPhase, topics.PHASE, node.qos)
    try:
        _until(lambda: pub.get_subscription_count() >= 1)
        node.on_joints(joints(0))
        pub.publish(phase(0, GaitPhase.PHASE_SINGLE_RIGHT))   # phase 0 serves sample 1
        time.sleep(0.05)
        node.on_joints(joints(1))
        late = threading.Thread(target=_publish_once_waiting, args=(node._phase_in, pub, phase(1, GaitPhase.PHASE_SINGLE_LEFT)))
        late.start()
        node.on_joints(joints(2))           # phase 1 late: waited for (or, on a starved machine, held)
        late.join()
        _until(lambda: (node.supervisor.check(), len(out.msgs))[1] == 3)
        assert [m.cycle for m in out.msgs] == [0, 1, 2]
        assert [m.stance_leg for m in out.msgs[1:]] == [HybridState.LEG_RIGHT, HybridState.LEG_LEFT]
        assert node._phase_in.taken == 2 and node._phase_in.waits == 1
    finally:
        src.destroy_node()
        node.destroy_node()
