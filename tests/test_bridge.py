"""The simulator bridge as a ROS 2 process, driven in lockstep by a zero-torque commander."""
import json
import math
import time

import numpy as np
import pytest

pytestmark = pytest.mark.graph

CYCLES = 700  # 1.05 s: enough for the unpowered robot to collapse


def _drive(tmp_path, name, *, nan_at=None):
    """Start sim_bridge (its ros2 run executable); answer every sample with zero torque."""
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rabbit_msgs.msg import MotorCommand, RawSensors
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from rabbit_control.graph.processes import ProcessGroup, ros_args

    log_dir = tmp_path / name
    final = log_dir / "final.json"
    sensors, clocks, truth = [], [], []
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("zero_commander", context=ctx)
    qos = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(MotorCommand, "/rabbit/hw/command", qos)

    def on_sensors(m):
        if sensors and sensors[-1].cycle == m.cycle:
            sensors.append(m)   # a re-publication: recorded, answered again (the bridge ignores duplicates)
        else:
            sensors.append(m)
        cmd = MotorCommand(cycle=m.cycle, mode=MotorCommand.MODE_PASSIVE)
        cmd.header.stamp = m.header.stamp
        if nan_at is not None and m.cycle == nan_at:
            cmd.effort = [0.0, float("nan"), 0.0, 0.0]
        pub.publish(cmd)

    node.create_subscription(RawSensors, "/rabbit/hw/sensors", on_sensors, qos)
    node.create_subscription(Clock, "/clock", clocks.append, qos)
    node.create_subscription(JointState, "/rabbit/sim/joint_states", truth.append, qos)
    ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    with ProcessGroup(log_dir) as group:
        group.start("sim_bridge", "rabbit_sim_bridge", "sim_bridge",
                    # gear friction off: with it, RABBIT's Coulomb friction (15 N m at the hips) holds the
                    # open stance up without torque
                    ros_args("sim_bridge", {"max_cycles": CYCLES, "final_status_file": str(final),
                                            "joint_friction": False,
                                            "wait_for_start": True, "start_delay_s": 0.3}))
        from std_msgs.msg import Empty
        from rabbit_runtime.qos import latched_qos
        start = node.create_publisher(Empty, "/rabbit/sim/start", latched_qos())
        t0 = time.monotonic()
        while node.count_subscribers("/rabbit/sim/start") < 1 or pub.get_subscription_count() < 1 \
                or node.count_publishers("/rabbit/sim/joint_states") < 1:
            ex.spin_once(timeout_sec=0.05)
            assert time.monotonic() - t0 < 30, "bridge did not come up"
        for _ in range(10):
            ex.spin_once(timeout_sec=0.05)
        start.publish(Empty())
        while (not truth or truth[-1].header.stamp.sec * 1e9 + truth[-1].header.stamp.nanosec < CYCLES * 1.5e6) \
                and time.monotonic() - t0 < 120:
            ex.spin_once(timeout_sec=0.05)
            group.check_alive()
        for _ in range(10):
            ex.spin_once(timeout_sec=0.02)
        group.stop()
    rclpy.shutdown(context=ctx)
    return sensors, clocks, truth, json.loads(final.read_text())


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    from rabbit_control.graph.domain import allocate_domain_id
    import os
    tmp = tmp_path_factory.mktemp("bridge")
    out = []
    with allocate_domain_id() as domain:
        os.environ["ROS_DOMAIN_ID"] = str(domain)
        try:
            for name in ("a", "b"):
                out.append(_drive(tmp, name))
        finally:
            os.environ.pop("ROS_DOMAIN_ID", None)
    return out


def test_one_sample_per_command_cycles_consecutive_clock_advancing_1p5_ms(two_runs):
    sensors, clocks, truth, final = two_runs[0]
    cycles = sorted({m.cycle for m in sensors})
    assert cycles == list(range(CYCLES + 1))
    assert final["commands_applied"] == CYCLES and final["commands_rejected"] == 0
    assert final["samples_published"] == CYCLES + 1
    stamps = sorted({c.clock.sec * 10**9 + c.clock.nanosec for c in clocks})
    assert stamps == [k * 1_500_000 for k in range(CYCLES + 1)]


def test_unpowered_robot_collapses_without_a_foot_below_the_ground(two_runs):
    from rabbit_description.model import RabbitModel
    _, _, truth, _ = two_runs[0]
    rabbit = RabbitModel()
    data = rabbit.create_data()
    hip_z = [m.position[1] for m in truth]
    assert hip_z[-1] < hip_z[0] - 0.2, "the robot did not collapse"
    lowest = min(float(rabbit.foot_positions(data, np.array(m.position))[:, 1].min()) for m in truth)
    assert lowest >= -1e-9


def test_two_runs_with_the_same_commands_give_identical_truth(two_runs):
    (_, _, ta, _), (_, _, tb, _) = two_runs
    pa = [(m.header.stamp.sec, m.header.stamp.nanosec, tuple(m.position), tuple(m.velocity)) for m in ta]
    pb = [(m.header.stamp.sec, m.header.stamp.nanosec, tuple(m.position), tuple(m.velocity)) for m in tb]
    assert len(pa) == CYCLES + 1
    assert pa == pb


def test_a_nan_command_is_rejected_counted_and_the_plant_keeps_integrating(tmp_path, ros_domain):
    sensors, _, truth, final = _drive(tmp_path, "nan", nan_at=100)
    assert final["commands_rejected"] == 1 and "not finite" in final["last_error"]
    assert final["commands_applied"] == CYCLES - 1
    assert all(math.isfinite(x) for m in truth for x in m.position)
    assert sorted({m.cycle for m in sensors}) == list(range(CYCLES + 1))
