"""The bridge's real-time loop with a commander that always answers late (3 ms, two periods).

What is checked is the bookkeeping, not the machine's speed: a 3 ms answer can never beat
a 1.5 ms deadline, so every period after the first is a miss and every answer is late,
whatever the load; and the late_commands policy decides whether those answers act.
"""
import json
import time

import pytest

pytestmark = pytest.mark.graph

CYCLES = 300
DELAY_S = 0.003


def _run(tmp_path, policy: str) -> dict:
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rabbit_msgs.msg import MotorCommand, RawSensors
    from std_msgs.msg import Empty

    from rabbit_control.graph.processes import ProcessGroup, ros_args
    from rabbit_runtime.qos import latched_qos

    log_dir = tmp_path / policy
    final = log_dir / "final.json"
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("late_commander", context=ctx)
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
    pub = node.create_publisher(MotorCommand, "/rabbit/hw/command", qos)
    due = []   # (time to answer, cycle)
    seen = set()

    def on_sensors(m):
        if m.cycle not in seen:
            seen.add(m.cycle)
            due.append((time.monotonic() + DELAY_S, int(m.cycle)))

    node.create_subscription(RawSensors, "/rabbit/hw/sensors", on_sensors, qos)
    ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        with ProcessGroup(log_dir) as group:
            group.start("sim_bridge", "rabbit_sim_bridge", "sim_bridge",
                        ros_args("sim_bridge", {"mode": "realtime", "executor": "events",
                                                "max_cycles": CYCLES, "final_status_file": str(final),
                                                "late_commands": policy, "joint_friction": False,
                                                "wait_for_start": True}))
            start = node.create_publisher(Empty, "/rabbit/sim/start", latched_qos())
            t0 = time.monotonic()
            while node.count_subscribers("/rabbit/sim/start") < 1 or pub.get_subscription_count() < 1:
                ex.spin_once(timeout_sec=0.05)
                assert time.monotonic() - t0 < 30, "bridge did not come up"
            start.publish(Empty())
            while max(seen, default=-1) < CYCLES and time.monotonic() - t0 < 60:
                ex.spin_once(timeout_sec=0.0005)
                now = time.monotonic()
                while due and due[0][0] <= now:
                    _, cycle = due.pop(0)
                    pub.publish(MotorCommand(cycle=cycle, effort=[0.5, 0.0, 0.5, 0.0],
                                             mode=MotorCommand.MODE_PASSIVE))
                group.check_alive()  # the bridge stays up after max_cycles, as in lockstep
            group.stop()
    finally:
        rclpy.shutdown(context=ctx)
    return json.loads(final.read_text())


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    import os
    from rabbit_control.graph.domain import allocate_domain_id
    tmp = tmp_path_factory.mktemp("rt_bridge")
    with allocate_domain_id() as domain:
        os.environ["ROS_DOMAIN_ID"] = str(domain)
        try:
            return {p: _run(tmp, p) for p in ("hold", "drop")}
        finally:
            os.environ.pop("ROS_DOMAIN_ID", None)


def test_every_period_after_the_first_is_a_miss_and_every_answer_late(runs):
    for policy, f in runs.items():
        assert f["cycle"] == CYCLES, policy
        assert f["realtime_ticks"] >= f["cycle"], policy
        assert f["commands_missing"] >= f["cycle"] - 1, policy   # only sample 0 (held until answered) is on time
        # every answer that reached the bridge (the commander, best effort, sees only some samples) was
        # late, and each counted once in the latency too: none can be under the commander's delay
        assert f["latency_samples"] > 10, policy
        assert f["commands_late"] == f["latency_samples"], policy
        assert f["latency_p50_ms"] >= DELAY_S * 1e3, policy


def test_late_commands_are_held_from_the_next_tick_or_dropped(runs):
    hold, drop = runs["hold"], runs["drop"]
    assert drop["commands_applied"] == 1           # the answer to sample 0; no late one ever acts
    # held: each late answer acts from the next tick (unless a newer one came before that tick)
    assert hold["commands_applied"] >= 0.5 * hold["latency_samples"] > 5
