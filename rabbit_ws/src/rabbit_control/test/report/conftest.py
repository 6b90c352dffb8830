"""A short synthetic walk recorded with the project's writer, for the report tests.

Not physics: a kinematically plausible pattern (straight-ish stance leg sweeping theta
from -0.15 to +0.15 rad in 0.5 s steps, swing knee folding, torques and forces shaped
like a walk) so that every figure has data of the right shape and units.
"""
import math

import pytest
from rclpy.serialization import serialize_message

from rabbit_control.recording.writer import BagWriter

PERIOD_S = 1.5e-3
STEP_S = 0.5
THETA_PLUS, THETA_MINUS = -0.15, 0.15   # rad
LEG_M, MASS_KG, G = 0.8, 32.0, 9.81
PITCH = 0.1

TOPICS = {
    "/rabbit/sim/joint_states": "sensor_msgs/msg/JointState",
    "/rabbit/state": "rabbit_msgs/msg/HybridState",
    "/rabbit/phase": "rabbit_msgs/msg/GaitPhase",
    "/rabbit/hzd/status": "rabbit_msgs/msg/HzdStatus",
    "/rabbit/hw/command": "rabbit_msgs/msg/MotorCommand",
    "/rabbit/sim/plant": "rabbit_msgs/msg/PlantState",
    "/rabbit/sim/status": "rabbit_msgs/msg/BridgeStatus",
}


def theta_dot(step, s):
    """A made-up theta rate [rad/s]: slower mid-step, settling from step to step."""
    return (THETA_MINUS - THETA_PLUS) / STEP_S * (1.1 - 0.2 * math.sin(math.pi * s)) + 0.1 * 0.6 ** step


def _stamp(header, k):
    ns = k * 1_500_000
    header.stamp.sec, header.stamp.nanosec = divmod(ns, 1_000_000_000)


def synthetic_walk(n_cycles):
    """Yield (topic, message, cycle) for a made-up walk of n_cycles samples."""
    from rabbit_msgs.msg import (BridgeStatus, GaitPhase, HybridState, HzdStatus, MotorCommand,
                                 PlantState)
    from sensor_msgs.msg import JointState

    names = ["base_x", "base_z", "base_pitch", "left_hip", "left_knee", "right_hip", "right_knee"]
    steps_per = int(round(STEP_S / PERIOD_S))
    foot_x = -LEG_M * math.sin(THETA_PLUS)
    q_prev = None
    for k in range(n_cycles):
        step, i = divmod(k, steps_per)
        s = i / steps_per
        st = step % 2                      # 0 left, 1 right stance
        theta = THETA_PLUS + s * (THETA_MINUS - THETA_PLUS)
        if i == 0 and step > 0:
            foot_x += 2 * LEG_M * math.sin(THETA_MINUS)
        hip_x, hip_z = foot_x + LEG_M * math.sin(theta), LEG_M * math.cos(theta)
        h = [theta - PITCH, 0.1, -theta - PITCH, 0.1 + 0.6 * math.sin(math.pi * s)]  # st hip/knee, sw hip/knee
        q = [hip_x, hip_z, PITCH, 0, 0, 0, 0]
        q[3 + 2 * st], q[4 + 2 * st], q[3 + 2 * (1 - st)], q[4 + 2 * (1 - st)] = h
        v = [0.0] * 7 if q_prev is None else [(a - b) / PERIOD_S for a, b in zip(q, q_prev)]
        q_prev = q
        t = k * PERIOD_S
        js = JointState(name=names, position=q, velocity=v, effort=[])
        _stamp(js.header, k)
        yield "/rabbit/sim/joint_states", js, k
        hs = HybridState(cycle=k, stance_leg=st, theta=theta, valid=True)
        hs.theta_dot = theta_dot(step, s)
        hs.sigma = 45.0 + 5.0 * 0.6 ** step + 3.0 * s   # converging step to step
        hs.q[:], hs.v[:] = q, v
        _stamp(hs.header, k)
        yield "/rabbit/state", hs, k
        ph = GaitPhase(cycle=k, phase=1 + st, previous_phase=2 - st, transition=(i == 0 and step > 0),
                       step=step, time_in_phase=i * PERIOD_S, theta_at_transition=THETA_MINUS)
        _stamp(ph.header, k)
        yield "/rabbit/phase", ph, k
        hz = HzdStatus(cycle=k, gait="synthetic", theta=theta, s=s, mode=2)
        noise = [0.01 * math.sin(40 * t + j) for j in range(4)]
        hz.h_desired[:] = h
        hz.h_actual[:] = [a + b for a, b in zip(h, noise)]
        hz.y[:] = noise
        _stamp(hz.header, k)
        yield "/rabbit/hzd/status", hz, k
        cmd = MotorCommand(cycle=k, mode=2)
        cmd.effort[:] = [30 * math.sin(2 * math.pi * s + j) for j in range(4)]
        _stamp(cmd.header, k)
        yield "/rabbit/hw/command", cmd, k
        pl = PlantState(cycle=k, kinetic_energy=20.0, potential_energy=MASS_KG * G * hip_z)
        nf = [0.0, 0.0]
        nf[st] = MASS_KG * G * (1 + 0.3 * math.sin(2 * math.pi * s))
        pl.normal_force[:] = nf
        pl.in_contact[:] = [nf[0] > 0, nf[1] > 0]
        pl.applied_effort[:] = cmd.effort
        _stamp(pl.header, k)
        yield "/rabbit/sim/plant", pl, k
        if k % 667 == 0:
            bs = BridgeStatus(cycle=k, mode="lockstep", commands_applied=k, commands_late=k // 1000)
            _stamp(bs.header, k)
            yield "/rabbit/sim/status", bs, k


def record(path, n_cycles, **options):
    with BagWriter(path, **options) as w:
        for name, type_name in TOPICS.items():
            w.add_topic(name, type_name)
        for topic, msg, k in synthetic_walk(n_cycles):
            t_ns = k * 1_500_000
            w.write(topic, serialize_message(msg), t_ns + 1000, t_ns, now_s=k * PERIOD_S)
        return dict(w.counts)


@pytest.fixture(scope="session")
def synth():
    """The generator and its constants (tests run in importlib mode: conftest is not importable)."""
    import sys
    return sys.modules[__name__]


@pytest.fixture(scope="session")
def synthetic_bag(tmp_path_factory):
    """(path, counts) of a 3 s synthetic walk (6 steps) at 667 Hz."""
    path = tmp_path_factory.mktemp("report") / "walk.mcap"
    counts = record(path, 2000)
    return path, counts
