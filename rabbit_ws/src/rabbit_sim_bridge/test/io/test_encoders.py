"""Sensor quantisation: the resolutions of seed Table 1 and the parameter file, the 50:1 motor gearing."""
import math

import numpy as np
import pytest

from rabbit_description.parameters import load_parameters
from rabbit_sim_bridge import SimConfig, Simulator
from rabbit_sim_bridge.io.encoders import absolute_counts, incremental_counts
from rabbit_sim_bridge.plant import PlantConfig


@pytest.fixture(scope="module")
def params():
    return load_parameters()


def test_absolute_joint_encoder_rounds_to_the_nearest_of_8192_counts(params):
    n = params.joint_encoder_counts_per_rev
    assert n == 8192  # seed Table 1
    step = 2 * math.pi / n
    assert absolute_counts(0.49 * step, n) == 0
    assert absolute_counts(0.51 * step, n) == 1
    assert absolute_counts(-0.51 * step, n) == -1
    assert absolute_counts(100.5 * step, n) == 101  # half a count rounds up
    rng = np.random.default_rng(3)
    for angle in rng.uniform(-3.0, 3.0, 500):
        c = absolute_counts(angle, n)
        assert isinstance(c, int)
        assert abs(c * step - angle) <= 0.5 * step + 1e-15
    # Single-turn: a full revolution reads the same.
    assert absolute_counts(0.3 + 2 * math.pi, n) == absolute_counts(0.3, n)


def test_incremental_encoder_counts_edges_from_power_on(params):
    n = params.motor_encoder_counts_per_rev
    assert n == 250  # seed Table 1, on the motor shaft
    step = 2 * math.pi / n
    assert incremental_counts(0.7, 0.7, n) == 0
    rng = np.random.default_rng(4)
    for ref, angle in rng.uniform(-20.0, 20.0, (500, 2)):
        c = incremental_counts(angle, ref, n)
        assert abs(c * step - (angle - ref)) < step  # within one count, whatever the start phase


def test_simulator_sensors_quantise_the_true_state_with_the_stated_resolutions(params):
    sim = Simulator(SimConfig(plant=PlantConfig(joint_friction=False)), params)
    start = sim.standing_state(stance_width_m=0.3, knee_rad=0.3)
    sim.reset(start)
    r0 = sim.read_sensors()
    assert r0.cycle == 0 and r0.motor_counts == (0, 0, 0, 0) and r0.boom_surge_counts == 0
    # Let the passive robot move, then compare every reading with the truth.
    for _ in range(200):
        sim.apply_command(sim.cycle, [0.0, 0.0, 0.0, 0.0])
        sim.step()
    r, t = sim.read_sensors(), sim.truth()
    q, q0 = np.array(t.q), np.array(start.q)
    joint_step = 2 * math.pi / params.joint_encoder_counts_per_rev
    motor_step = 2 * math.pi / (params.motor_encoder_counts_per_rev * params.gear_ratio)  # in joint radians
    boom_step = 2 * math.pi / params.boom_encoder_counts_per_rev
    for i, j in enumerate((3, 4, 5, 6)):
        assert all(isinstance(c, int) for c in (r.joint_counts[i], r.motor_counts[i]))
        assert abs(r.joint_counts[i] * joint_step - q[j]) <= 0.5 * joint_step + 1e-15
        # The motor encoder sees the joint's displacement 50 times magnified: 12500 counts per joint turn.
        assert abs(r.motor_counts[i] * motor_step - (q[j] - q0[j])) < motor_step
    assert abs(q[3] - q0[3]) > 0.05, "the joints must have moved for this test to mean anything"
    assert params.motor_encoder_counts_per_rev * params.gear_ratio == 12500
    assert abs(r.torso_counts * 2 * math.pi / params.torso_encoder_counts_per_rev - q[2]) \
        <= 0.5 * 2 * math.pi / params.torso_encoder_counts_per_rev + 1e-15
    radius, pivot = params.boom_radius_m, params.boom_pivot_height_m
    hip_height = pivot + radius * math.sin(r.boom_pitch_counts * boom_step)
    assert abs(hip_height - q[1]) <= radius * 0.5 * boom_step * 1.0001
    assert abs(r.boom_surge_counts * boom_step * radius - (q[0] - q0[0])) < boom_step * radius
    assert r.contact == t.in_contact


def test_encoder_readings_carry_no_velocity_and_repeat_within_a_cycle(params):
    sim = Simulator(SimConfig(), params)
    a, b = sim.read_sensors(), sim.read_sensors()
    assert a is b
    assert set(vars(a)) == {"cycle", "time_s", "joint_counts", "motor_counts", "torso_counts", "boom_surge_counts",
                            "boom_pitch_counts", "contact"}
