"""The plant's single-support fast path (floats instead of 7-vectors, the stage calls inlined) is
the general path bit for bit: the stages, the end of a step and the solve at a state equal
stage_acceleration / evaluate + solve with JointFriction.generalized_force, and the RK4 step on
floats equals rk4_step, on random states and torques."""
import numpy as np
import pytest

from rabbit_description.parameters import load_parameters
from rabbit_sim_bridge.plant import ContactMode, FootMode, HybridPlant, PlantConfig
from rabbit_sim_bridge.plant.integrator import rk4_step, rk4_step_values


@pytest.fixture(scope="module", params=[True, False], ids=["friction", "no friction"])
def plant(request):
    return HybridPlant(load_parameters(), PlantConfig(joint_friction=request.param))


def random_state(rng):
    q = np.concatenate([rng.uniform(-1.0, 1.0, 2), rng.uniform(-1.5, 1.5, 5)])
    v = rng.normal(0.0, 2.0, 7)
    motor = tuple(np.concatenate([rng.normal(0.0, 30.0, 3), rng.normal(0.0, 60.0, 4)]).tolist())
    return q, v, motor


@pytest.mark.parametrize("stance", [0, 1])
def test_the_sticking_stages_are_the_general_stage_and_solve_bit_for_bit(plant, stance):
    dyn, friction = plant.dynamics, plant.joint_friction
    mode = ContactMode.from_contact((stance == 0, stance == 1))
    rng = np.random.default_rng(stance)
    for _ in range(50):
        q, v, motor = random_state(rng)
        stages = dyn.stage_accelerator_values(mode, friction, motor)
        general = dyn.stage_accelerator(mode, friction, motor)
        assert stages(q.tolist(), v.tolist()) == general(q, v).tolist()
        terms, qdd, forces = stages.end(q.tolist(), v.tolist())
        ref_terms = dyn.evaluate(q.copy(), v.copy())
        qdd_ref, forces_ref = dyn.solve(ref_terms, friction.generalized_force(motor, v), mode)
        assert qdd.tolist() == qdd_ref.tolist() and forces.tolist() == forces_ref.tolist()
        assert terms.q.tolist() == q.tolist() and terms.v.tolist() == v.tolist()
        for leg in (0, 1):
            assert terms.foot_position(leg) == ref_terms.foot_position(leg)
            assert terms.foot_bias(leg).tolist() == ref_terms.foot_bias(leg).tolist()
        qdd2, forces2 = stages.solve(dyn.evaluate(q.copy(), v.copy()))
        assert qdd2.tolist() == qdd_ref.tolist() and forces2.tolist() == forces_ref.tolist()


def test_no_fast_path_where_it_does_not_apply(plant):
    dyn, friction = plant.dynamics, plant.joint_friction
    motor = (0.0,) * 7
    assert dyn.stage_accelerator_values(ContactMode.from_contact((True, True)), friction, motor) is None
    assert dyn.stage_accelerator_values(ContactMode.from_contact((False, False)), friction, motor) is None
    sliding = ContactMode.from_contact((True, False)).with_foot(0, FootMode.SLIDE, 1)
    assert dyn.stage_accelerator_values(sliding, friction, motor) is None


def test_the_rk4_step_on_floats_is_rk4_step_bit_for_bit():
    rng = np.random.default_rng(9)
    A = rng.normal(size=(7, 14))
    for _ in range(200):
        q, v, a0 = rng.normal(size=7), rng.normal(size=7), rng.normal(size=7)
        h = rng.uniform(1e-5, 2e-3)

        def accel(qq, vv):
            return np.tanh(A @ np.concatenate((qq, vv)))

        def accel_values(qq, vv):
            return accel(np.array(qq), np.array(vv)).tolist()
        q1, v1 = rk4_step(q, v, a0, h, accel)
        q2, v2 = rk4_step_values(q.tolist(), v.tolist(), a0.tolist(), h, accel_values)
        assert list(q2) == q1.tolist() and list(v2) == v1.tolist()


def test_a_deep_copy_of_the_plant_steps_as_the_original():
    import copy
    from rabbit_sim_bridge.plant.states import pinned_state
    plant = HybridPlant(load_parameters(), PlantConfig())
    plant.reset(*pinned_state(plant.rabbit, 0, [0.05, 0.1, 0.15, -0.4, 1.3], [0.2, -0.3, 0.1, 0.8, -0.6]))
    rng = np.random.default_rng(4)
    torques = rng.normal(0.0, 30.0, (60, 4))
    for u in torques[:30]:
        plant.step(u, plant.t_s + 0.0015)
    twin = copy.deepcopy(plant)
    for u in torques[30:]:
        assert [str(e) for e in plant.step(u, plant.t_s + 0.0015)] == [str(e) for e in twin.step(u, twin.t_s + 0.0015)]
        assert plant.q.tolist() == twin.q.tolist() and plant.v.tolist() == twin.v.tolist()
        assert plant.forces.tolist() == twin.forces.tolist()
