"""The commander side of the sim bridge's graph tests (test_bridge.py, test_realtime_bridge.py):
a node on its own rclpy Context publishing /rabbit/hw/command, its executor, the start signal to
a bridge started with ``wait_for_start``, and an isolated ROS domain for module-scoped fixtures."""
from __future__ import annotations

import contextlib
import os
import time
from typing import Iterator, Sequence


@contextlib.contextmanager
def commander(name: str, qos) -> Iterator[tuple]:
    """(node, pub, ex): node ``name`` on its own Context, its MotorCommand publisher on
    /rabbit/hw/command with ``qos``, and a single-threaded executor serving it; node and
    Context are shut down on exit."""
    import rclpy
    from rabbit_msgs.msg import MotorCommand

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = None
    try:
        node = rclpy.create_node(name, context=ctx)
        pub = node.create_publisher(MotorCommand, "/rabbit/hw/command", qos)
        ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        yield node, pub, ex
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def start_bridge(node, ex, pub, *, publishing: Sequence[str] = (), settle_spins: int = 0,
                 timeout_s: float = 30.0) -> float:
    """Wait until the bridge subscribes to /rabbit/sim/start and to ``pub`` (and publishes every topic
    in ``publishing``), spin ``settle_spins`` more times (50 ms each), send the start signal.
    Returns the monotonic time the wait began."""
    from std_msgs.msg import Empty
    from rabbit_runtime.qos import latched_qos

    start = node.create_publisher(Empty, "/rabbit/sim/start", latched_qos())
    t0 = time.monotonic()
    while node.count_subscribers("/rabbit/sim/start") < 1 or pub.get_subscription_count() < 1 \
            or any(node.count_publishers(t) < 1 for t in publishing):
        ex.spin_once(timeout_sec=0.05)
        assert time.monotonic() - t0 < timeout_s, "bridge did not come up"
    for _ in range(settle_spins):
        ex.spin_once(timeout_sec=0.05)
    start.publish(Empty())
    return t0


@contextlib.contextmanager
def isolated_domain(*, localhost_only: bool = False) -> Iterator[int]:
    """A ROS_DOMAIN_ID of its own in os.environ for the block (the per-test ``ros_domain`` fixture's
    counterpart for module-scoped fixtures); ``localhost_only``: ROS_AUTOMATIC_DISCOVERY_RANGE =
    LOCALHOST too. Both restored on exit."""
    from rabbit_control.graph.domain import allocate_domain_id

    saved = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
    with allocate_domain_id() as domain:
        os.environ["ROS_DOMAIN_ID"] = str(domain)
        if localhost_only:
            os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        try:
            yield domain
        finally:
            os.environ.pop("ROS_DOMAIN_ID", None)
            if localhost_only:
                if saved is None:
                    os.environ.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
                else:
                    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = saved
