"""Static double support: with gravity-compensating torques the robot stays put and the ground
carries exactly its weight."""
import numpy as np
import pytest

from rabbit_description.parameters import load_parameters
from rabbit_sim_bridge.plant import HybridPlant, PlantConfig
from rabbit_sim_bridge.plant.contact import FootMode
from rabbit_sim_bridge.plant.states import standing_state


@pytest.mark.parametrize("pitch_rad", [0.0, 0.15])
def test_static_double_support_vertical_reactions_sum_to_the_weight(standing_torques, pitch_rad):
    params = load_parameters()
    plant = HybridPlant(params, PlantConfig(joint_friction=False))
    q, v, contact = standing_state(plant.rabbit, stance_width_m=0.35, knee_rad=0.3, pitch_rad=pitch_rad)
    plant.reset(q, v, contact)
    u, f_n = standing_torques(plant.rabbit, q)
    weight = plant.rabbit.total_mass_kg * params.gravity_mps2
    for k in range(1, 101):  # 0.15 s
        events = plant.step(u, k * 0.0015)
        assert events == ()
        forces = plant.forces
        assert forces[:, 1].sum() == pytest.approx(weight, rel=1e-9)
        np.testing.assert_allclose(forces[:, 1], f_n, rtol=1e-6)
        np.testing.assert_allclose(forces[:, 0], 0.0, atol=1e-6)
    assert plant.mode.feet == (FootMode.STICK, FootMode.STICK)
    np.testing.assert_allclose(plant.q, q, atol=1e-9)
    np.testing.assert_allclose(plant.v, 0.0, atol=1e-8)
    assert weight == pytest.approx(32.0 * 9.81)


def test_static_double_support_with_a_torso_load_carries_the_heavier_weight(standing_torques):
    params = load_parameters().perturbed(torso_extra_mass_kg=10.0)  # seed: +10 kg on the torso
    plant = HybridPlant(params, PlantConfig(joint_friction=False))
    q, v, contact = standing_state(plant.rabbit, stance_width_m=0.35, knee_rad=0.3)
    plant.reset(q, v, contact)
    u, _ = standing_torques(plant.rabbit, q)
    plant.step(u, 0.0015)
    assert plant.forces[:, 1].sum() == pytest.approx(42.0 * params.gravity_mps2, rel=1e-9)
