"""The bridge node's final counters say what it handed to the middleware, per topic, even when a shutdown
cuts a sample short, and count every re-publication of a waiting sample (node.SimBridgeNode.final_status).

`rabbit walk` SIGTERMs a real-time bridge at its decision; rclpy's handler shuts the context down, and
the next rcl call of the cycle (the truth's subscription count, a publish) raises "context is invalid".
When that lands after sample k's sensor message went out, a recording holds sample k: the counters must
count it (they once said 3339 samples for a bag of 3340), and on each topic exactly what was handed over.
Driven in-process (the node's own publishing calls, no spinning), in a ROS domain of its own.
"""
import time

import pytest
import rclpy
from rclpy.parameter import Parameter

from rabbit_runtime import topics

SAMPLES = 3   # sample SAMPLES - 1 is cut short after its sensor message


@pytest.fixture
def context():
    from rabbit_control.graph.domain import allocate_domain_id
    with allocate_domain_id() as domain:
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=domain)
        try:
            yield ctx
        finally:
            rclpy.try_shutdown(context=ctx)


def _matched(pub, timeout_s=10.0) -> None:
    t_end = time.monotonic() + timeout_s
    while pub.get_subscription_count() < 1:
        assert time.monotonic() < t_end, f"{pub.topic_name}: no subscriber matched"
        time.sleep(0.01)


@pytest.mark.parametrize("mode", ["realtime", "lockstep"])
def test_a_sample_cut_short_by_the_shutdown_is_counted_on_each_topic_it_reached(context, mode):
    from rabbit_msgs.msg import PlantState
    from rclpy.qos import qos_profile_sensor_data   # best effort: matches the writers of both modes
    from sensor_msgs.msg import JointState
    from rabbit_sim_bridge.node import SimBridgeNode

    bridge = SimBridgeNode(context=context, parameter_overrides=[Parameter("mode", value=mode)])
    observer = rclpy.create_node("truth_observer", context=context)   # the truth and plant go out to a reader only
    try:
        observer.create_subscription(JointState, topics.SIM_JOINT_STATES, lambda m: None, qos_profile_sensor_data)
        observer.create_subscription(PlantState, topics.SIM_PLANT, lambda m: None, qos_profile_sensor_data)
        _matched(bridge.pub_truth)
        _matched(bridge.pub_plant)
        handed = {}   # what the middleware took (its publish returned), per topic

        def counting(pub, cut_after=None):
            send, name = pub._pub, pub.topic_name

            def publish(data):
                send(data)
                handed[name] = handed.get(name, 0) + 1
                if handed[name] == cut_after:   # SIGTERM lands here: rclpy's handler shuts the context down
                    rclpy.shutdown(context=context)
            pub._pub = publish

        counting(bridge.pub_sensors, cut_after=SAMPLES)
        for p in (bridge.pub_clock, bridge.pub_truth, bridge.pub_plant):
            counting(p)
        for k in range(SAMPLES):
            if k == SAMPLES - 1:
                with pytest.raises(Exception, match="context is invalid"):   # what run_nodes takes for the shutdown
                    bridge._publish_sample()
                break
            bridge._publish_sample()
            bridge._apply(k, [0.0] * 4)
            bridge._step_plant()

        final = bridge.final_status()
        sensors = bridge.name_of(topics.HW_SENSORS)
        assert handed[sensors] == SAMPLES
        assert final["samples_published"] == SAMPLES            # the sample cut short went out: it counts
        assert final["published"][sensors] == SAMPLES
        assert final["published"][bridge.name_of(topics.SIM_JOINT_STATES)] == SAMPLES - 1   # it never reached these
        assert final["published"][bridge.name_of(topics.SIM_PLANT)] == SAMPLES - 1
        assert final["published"] == {t: handed.get(t, 0) for t in final["published"]}
    finally:
        observer.destroy_node()
        bridge.destroy_node()


class _Checks:
    """A context that is ok for ``n`` checks, then not: the real-time loop (drive) serves ``n`` ticks."""

    def __init__(self, n: int):
        self.n = n

    def ok(self) -> bool:
        self.n -= 1
        return self.n >= 0


class _Idle:
    """An executor with nothing to run (no command comes): spin_once only waits."""

    def spin_once(self, timeout_sec=None) -> None:
        time.sleep(timeout_sec or 0.0)


@pytest.mark.parametrize("mode", ["realtime", "lockstep"])
def test_every_re_publication_of_a_waiting_sample_is_counted(context, mode):
    """Sample 0, never answered, goes out again -- in lockstep from the timer (every republish_period_s),
    in real time at every tick of the start-up: ``sensor_republishes`` counts both, so the sensors' count
    is the samples plus their re-publications."""
    from rabbit_sim_bridge.node import SimBridgeNode

    bridge = SimBridgeNode(context=context, parameter_overrides=[Parameter("mode", value=mode)])
    try:
        if mode == "realtime":
            ticks = 5
            bridge.drive(_Idle(), _Checks(ticks))   # the first tick publishes sample 0, each later one re-publishes it
            again = ticks - 1
        else:
            assert bridge.lock.start(time.monotonic())
            bridge._publish_sample()
            again = 3
            for _ in range(again):
                time.sleep(0.6 * bridge.cfg.republish_period_s)   # the timer re-publishes half a period after the last
                bridge._on_lockstep_timer()
        final = bridge.final_status()
        sensors = bridge.name_of(topics.HW_SENSORS)
        assert final["samples_published"] == 1 and final["cycle"] == 0
        assert final["sensor_republishes"] == again, final
        assert final["published"][sensors] == final["samples_published"] + final["sensor_republishes"]
    finally:
        bridge.destroy_node()
