"""The Simulator: command validation and saturation, lockstep determinism, pushes, settings."""
import math

import numpy as np
import pytest

from rabbit_description.errors import RabbitError
from rabbit_description.parameters import load_parameters
from rabbit_sim_bridge import (ConfigError, InitialState, InitialStateError, InputError, PlantConfig, PlantError,
                               SensorConfig, SimConfig, Simulator)


@pytest.fixture(scope="module")
def params():
    return load_parameters()


def _sim(params, **plant):
    return Simulator(SimConfig(plant=PlantConfig(**plant)), params)


@pytest.mark.parametrize("cycle_offset, effort, fragment", [
    (0, [0.0, float("nan"), 0.0, 0.0], "left_knee is nan"),
    (0, [0.0, 0.0, float("inf"), 0.0], "right_hip is inf"),
    (0, [0.0, 0.0, -float("inf"), 0.0], "right_hip is -inf"),
    (0, [1.0, 2.0, 3.0], "3 values, expected 4"),
    (0, [1.0, 2.0, 3.0, 4.0, 5.0], "5 values, expected 4"),
    (0, [1.0, "x", 3.0, 4.0], "left_knee is not a number"),
    (0, 12.0, "not a sequence"),
    (-1, [1.0, 2.0, 3.0, 4.0], "wrong cycle"),
    (+1, [1.0, 2.0, 3.0, 4.0], "wrong cycle"),
])
def test_bad_commands_are_rejected_with_a_reason_counted_and_the_held_command_kept(params, cycle_offset, effort,
                                                                                  fragment):
    sim = _sim(params, joint_friction=False)
    sim.apply_command(0, [10.0, -10.0, 5.0, -5.0])
    sim.step()
    check = sim.apply_command(sim.cycle + cycle_offset, effort)
    assert not check.accepted and fragment in check.reason and f"cycle {sim.cycle}" in check.reason
    assert check.effort_nm == (10.0, -10.0, 5.0, -5.0)
    assert sim.counters.rejected == 1 and sim.counters.applied == 1 and sim.counters.last_error == check.reason
    sim.step()  # the previous command is still the one applied
    assert sim.truth().motor_effort == (10.0, -10.0, 5.0, -5.0)
    assert all(math.isfinite(x) for x in sim.truth().q + sim.truth().v)


def test_efforts_over_the_torque_limit_are_saturated_and_flagged(params):
    sim = _sim(params, joint_friction=False)
    limit = params.torque_limit_nm
    assert limit == 150.0  # the parameter file's actuator peak torque
    check = sim.apply_command(0, [200.0, -151.0, 149.0, 0.0])
    assert check.accepted and check.effort_nm == (150.0, -150.0, 149.0, 0.0)
    assert check.saturated == (True, True, False, False)
    report = sim.step()
    assert report.saturated == ("left_hip", "left_knee")
    assert [str(e) for e in report.events if e.kind == "saturated"] == ["saturated left_hip", "saturated left_knee"]
    assert "saturated left_hip" in sim.truth().events
    assert sim.truth().motor_effort == (150.0, -150.0, 149.0, 0.0)
    sim.step()  # held for a second period: counted per joint-period
    assert sim.counters.saturated == 4


def test_a_lower_torque_limit_from_the_settings_bites_at_35_nm(params):
    sim = _sim(params, torque_limit_nm=35.0)  # the seed's first experiments capped the commands at 35 N m
    check = sim.apply_command(0, [40.0, 0.0, 0.0, -36.0])
    assert check.effort_nm == (35.0, 0.0, 0.0, -35.0)


def _run(params, n, seed):
    """A lockstep run with a state-feedback command stream, a push, friction and bouncing switches."""
    sim = Simulator(SimConfig(seed=seed, sensors=SensorConfig(bounce_s=0.005)), params)
    sim.reset(sim.standing_state(height_m=0.01))
    q_ref = np.array(sim.truth().q[3:])
    truths, readings = [], []
    for k in range(n):
        reading = sim.read_sensors()
        t = sim.truth()
        u = 300.0 * (q_ref - np.array(t.q[3:])) - 5.0 * np.array(t.v[3:])
        sim.apply_command(reading.cycle, u.tolist())
        if k == 50:
            sim.push([40.0, 0.0], 0.1)
        sim.step()
        truths.append(sim.truth())
        readings.append(sim.read_sensors())
    return truths, readings


def test_lockstep_runs_with_the_same_command_stream_are_bit_identical(params):
    a_truth, a_read = _run(params, 150, seed=3)
    b_truth, b_read = _run(params, 150, seed=3)
    assert a_truth == b_truth  # dataclass equality: every float compared exactly
    assert a_read == b_read
    assert any("impact" in e for t in a_truth for e in t.events), "the run includes a touchdown"


def test_a_push_changes_the_momentum_by_its_impulse(params):
    """In flight the only horizontal force is the push: m dv_com,x = F_x * duration (the push ends
    between two samples, inside a period)."""
    sim = _sim(params, joint_friction=False)
    state = sim.standing_state(height_m=1.0)
    sim.reset(state)
    rabbit = sim.plant.rabbit
    data = rabbit.create_data()
    force_n, duration_s = 50.0, 0.01  # 6.67 periods
    sim.push([force_n, 0.0], duration_s)
    for _ in range(10):
        sim.apply_command(sim.cycle, [0.0, 0.0, 0.0, 0.0])
        sim.step()
    t = sim.truth()
    _, v_com = rabbit.center_of_mass(data, np.array(t.q), np.array(t.v))
    assert rabbit.total_mass_kg * v_com[0] == pytest.approx(force_n * duration_s, rel=1e-9)


def test_bad_pushes_and_settings_raise_errors_that_name_the_problem(params):
    sim = _sim(params)
    with pytest.raises(InputError, match="force must be 2 finite numbers"):
        sim.push([float("nan"), 0.0], 0.1)
    with pytest.raises(InputError, match="duration_s"):
        sim.push([1.0, 0.0], -1.0)
    with pytest.raises(InputError, match="within \\+-2000 N"):   # PUSH_LIMITS: the bridge's and the offline loop's
        sim.push([0.0, 1e308], 0.1)
    with pytest.raises(InputError, match="duration_s must be in"):
        sim.push([1.0, 0.0], 11.0)
    with pytest.raises(ConfigError, match="PlantConfig.ground"):
        PlantConfig(ground="soft")
    with pytest.raises(ConfigError, match="PlantConfig.rigid_substeps"):
        PlantConfig(rigid_substeps=0)
    with pytest.raises(ConfigError, match="'ground_stiffness' is unknown"):
        SimConfig.from_mapping({"ground_stiffness": 1.0})
    cfg = SimConfig.from_mapping({"ground": "compliant", "bounce_s": 0.004, "seed": 2, "joint_friction": False})
    assert (cfg.plant.ground, cfg.sensors.bounce_s, cfg.seed) == ("compliant", 0.004, 2)
    assert cfg.plant.joint_friction is False
    assert issubclass(ConfigError, RabbitError) and issubclass(InputError, RabbitError)


def test_inconsistent_initial_states_are_refused(params):
    sim = _sim(params)
    good = sim.standing_state()
    lifted = InitialState(good.q[:1] + (good.q[1] + 0.01,) + good.q[2:], good.v, (True, True))
    with pytest.raises(InitialStateError, match="declared on the ground but is at z = 1.000e-02 m"):
        sim.reset(lifted)
    moving = InitialState(good.q, (0.5,) + good.v[1:], (True, True))
    with pytest.raises(InitialStateError, match="must be at rest"):
        sim.reset(moving)
    with pytest.raises(InitialStateError, match="has 6 values"):
        sim.reset(InitialState(good.q[:6], good.v, (True, True)))
    sunk = InitialState(good.q[:1] + (good.q[1] - 0.01,) + good.q[2:], good.v, (False, False))
    with pytest.raises(InitialStateError, match="below the ground"):
        sim.reset(sunk)


def test_the_plant_refuses_non_finite_torques_and_keeps_its_state(params):
    sim = _sim(params)
    plant = sim.plant
    q, t = plant.q, plant.t_s
    with pytest.raises(PlantError, match="4 finite torques"):
        plant.step(np.array([0.0, np.nan, 0.0, 0.0]), t + 0.0015)
    np.testing.assert_array_equal(plant.q, q)
    assert plant.t_s == t


def test_pinned_initial_state_puts_the_stance_foot_on_the_ground_at_rest(params):
    sim = _sim(params)
    state = sim.pinned_state(1, [0.1, -0.4, 1.2, 0.2, 0.1], [0.5, -1.0, 0.3, 0.8, -0.2], foot_x_m=0.3)
    sim.reset(state)
    rabbit = sim.plant.rabbit
    data = rabbit.create_data()
    t = sim.truth()
    np.testing.assert_allclose(rabbit.foot_position(data, np.array(t.q), 1), [0.3, 0.0], atol=1e-12)
    np.testing.assert_allclose(rabbit.foot_velocity(data, np.array(t.q), np.array(t.v), 1), 0.0, atol=1e-12)
    assert t.in_contact == (False, True) and t.contact_modes == ("free", "stick")


def test_the_joint_truth_is_the_truths_own_q_v_and_applied_effort_bit_for_bit(params):
    # the bridge publishes /rabbit/sim/joint_states from joint_truth() when nobody reads the plant
    # state (whose energies need a mass matrix): the observer must see the same numbers either way
    sim = _sim(params)
    for k in range(40):
        sim.apply_command(sim.cycle, [40.0 * math.sin(k), -30.0, 200.0, -5.0])   # one saturated
        sim.step()
        cheap = sim.joint_truth()                   # before truth(): from the plant
        t = sim.truth()
        assert [x.hex() for x in sum(cheap, ())] == [x.hex() for x in t.q + t.v + t.applied_effort]
        assert sim.joint_truth() == (t.q, t.v, t.applied_effort)   # after: the cached truth's
