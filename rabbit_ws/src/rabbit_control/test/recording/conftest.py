"""Real rabbit_msgs / sensor_msgs messages for the recording tests (rclpy serialisation, no node)."""
import math

import pytest


def sample_messages(n):
    """(topic, type, message) triples covering every rabbit_msgs type and JointState."""
    from rabbit_msgs.msg import (ContactState, GaitPhase, HybridState, HzdStatus, MotorCommand, PlantState,
                                 Push, RawSensors)
    from sensor_msgs.msg import JointState

    out = []
    for k in range(n):
        sec, nsec = divmod(k * 1_500_000, 1_000_000_000)
        js = JointState(name=["base_x", "left_hip"], position=[0.01 * k, -0.0], velocity=[math.pi, 1e-300],
                        effort=[float("nan")] if k % 7 == 0 else [])
        js.header.stamp.sec, js.header.stamp.nanosec = sec, nsec
        raw = RawSensors(cycle=k, torso_counts=-k, boom_surge_counts=2**31 - 1 - k)
        raw.joint_counts[:] = [k, -k, 8191, -8192]
        raw.contact[:] = [k % 2 == 0, True]
        cmd = MotorCommand(cycle=k, mode=MotorCommand.MODE_WALK)
        cmd.effort[:] = [1.0 / (k + 1), -2.5, 1e-17 * k, -0.0]
        cmd.header.stamp.sec, cmd.header.stamp.nanosec = sec, nsec
        hs = HybridState(cycle=k, stance_leg=k % 2, theta=0.1 * math.sin(k), sigma=42.0 + k, valid=True)
        hs.q[:] = [0.1 * k, 0.8, 0.05, 0.3, 0.2, -0.3, 0.4]
        ph = GaitPhase(cycle=k, phase=1 + k % 2, step=k // 3, reason=f"touchdown, theta {0.19 + k:.2f} rad ✓")
        hz = HzdStatus(cycle=k, gait="seed_0.75", s=k / n)
        hz.y[:] = [1e-3 * k, 0, 0, -1e-3 * k]
        pl = PlantState(cycle=k, events=["impact left"] if k % 5 == 0 else [])
        pl.normal_force[:] = [300.5 + k, 0.0]
        cs = ContactState(cycle=k)
        cs.bounces[:] = [k, 2 * k]
        push = Push(duration=0.2)
        push.force.x = 50.0
        out += [("/rabbit/sim/joint_states", "sensor_msgs/msg/JointState", js),
                ("/rabbit/hw/sensors", "rabbit_msgs/msg/RawSensors", raw),
                ("/rabbit/hw/command", "rabbit_msgs/msg/MotorCommand", cmd),
                ("/rabbit/state", "rabbit_msgs/msg/HybridState", hs),
                ("/rabbit/phase", "rabbit_msgs/msg/GaitPhase", ph),
                ("/rabbit/hzd/status", "rabbit_msgs/msg/HzdStatus", hz),
                ("/rabbit/sim/plant", "rabbit_msgs/msg/PlantState", pl),
                ("/rabbit/contacts", "rabbit_msgs/msg/ContactState", cs),
                ("/rabbit/sim/push", "rabbit_msgs/msg/Push", push)]
    return out


@pytest.fixture
def messages():
    return sample_messages(40)
