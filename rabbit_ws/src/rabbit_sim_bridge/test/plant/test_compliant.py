"""Compliant ground (Hunt-Crossley normal force, regularised Coulomb friction): a standing robot
settles into the ground by the spring's static deflection and the ground carries its weight."""
import numpy as np
import pytest

from rabbit_description.parameters import load_parameters
from rabbit_sim_bridge.plant import HybridPlant, PlantConfig
from rabbit_sim_bridge.plant.states import standing_state

PERIOD_S = 0.0015
KP = np.array([2000.0, 1500.0, 2000.0, 1500.0])  # IJRR's joint PD gains (hip, knee)
KD = np.array([10.0, 10.0, 10.0, 10.0])


def test_standing_robot_settles_into_compliant_ground_with_the_static_penetration(standing_torques):
    params = load_parameters()
    plant = HybridPlant(params, PlantConfig(ground="compliant", joint_friction=False))
    # Straight legs: the CoM is midway between the feet, so the drop excites no rocking.
    q_ref, v, contact = standing_state(plant.rabbit, stance_width_m=0.35, knee_rad=0.0)
    plant.reset(q_ref, v, contact)
    u_ff, f_n_rigid = standing_torques(plant.rabbit, q_ref)
    events = []
    for k in range(1, 601):  # 0.9 s
        u = u_ff + KP * (q_ref[3:] - plant.q[3:]) - KD * plant.v[3:]
        events += plant.step(u, k * PERIOD_S)
    data = plant.rabbit.create_data()
    feet_z = plant.rabbit.foot_positions(data, plant.q)[:, 1]
    forces = plant.forces
    weight = plant.rabbit.total_mass_kg * params.gravity_mps2
    # The same total vertical force as on rigid ground, shared as the rigid solution shares it.
    assert forces[:, 1].sum() == pytest.approx(weight, rel=2e-3)
    np.testing.assert_allclose(forces[:, 1], f_n_rigid, rtol=2e-3)
    # Each foot sits at the spring's static deflection d = (F_N / k)^(1/n) ...
    depth = -feet_z
    for leg in (0, 1):
        assert depth[leg] == pytest.approx(plant.ground.static_penetration_m(forces[leg, 1]), rel=1e-2)
    # ... which is of the order of a millimetre for RABBIT on this ground (half the weight per foot).
    expected = plant.ground.static_penetration_m(weight / 2)
    assert 0.5 * expected < depth.min() <= depth.max() < 2.0 * expected
    assert 2e-4 < expected < 5e-3
    assert np.max(np.abs(plant.v)) < 1e-3, "settled"
    assert {(e.kind, e.leg) for e in events} >= {("touchdown", 0), ("touchdown", 1)}
    assert plant.in_contact == (True, True)


def test_compliant_drop_lands_without_a_rigid_impact_and_reports_touchdowns():
    params = load_parameters()
    plant = HybridPlant(params, PlantConfig(ground="compliant", joint_friction=False))
    q, v, contact = standing_state(plant.rabbit, stance_width_m=0.3, knee_rad=0.3, height_m=0.02)
    plant.reset(q, v, contact)
    events, peak = [], 0.0
    for k in range(1, 134):  # 0.2 s
        events += plant.step(np.zeros(4), k * PERIOD_S)
        peak = max(peak, float(plant.forces[:, 1].sum()))
    kinds = {e.kind for e in events}
    assert "impact" not in kinds and "touchdown" in kinds
    first = min(e.time_s for e in events if e.kind == "touchdown")
    assert first == pytest.approx(np.sqrt(2 * 0.02 / params.gravity_mps2), abs=PERIOD_S / 10)
    # Landing is a finite-force event: the ground pushes harder than the weight while it stops the fall.
    assert peak > plant.rabbit.total_mass_kg * params.gravity_mps2


def test_default_compliant_substep_resolves_a_landing_like_a_four_times_finer_one(standing_torques):
    """The stiff contact (and the steep regularised friction) is integrated accurately at the default
    substep: a 5 cm drop onto the ground, caught by a joint PD, ends where 4x finer steps put it."""
    params = load_parameters()
    finals = []
    for substeps in (PlantConfig().compliant_substeps, 4 * PlantConfig().compliant_substeps):
        plant = HybridPlant(params, PlantConfig(ground="compliant", compliant_substeps=substeps))
        q_ref, _, _ = standing_state(plant.rabbit, stance_width_m=0.35, knee_rad=0.3)
        u_ff, _ = standing_torques(plant.rabbit, q_ref)
        plant.reset(*standing_state(plant.rabbit, stance_width_m=0.35, knee_rad=0.3, height_m=0.05))
        peak = 0.0
        for k in range(1, 134):  # 0.2 s: fall, landing, rebound
            plant.step(u_ff + KP * (q_ref[3:] - plant.q[3:]) - KD * plant.v[3:], k * PERIOD_S)
            peak = max(peak, float(plant.forces[:, 1].max()))
        finals.append((plant.q, peak))
    (q_default, peak_default), (q_fine, peak_fine) = finals
    assert peak_fine > 1000.0, "a hard landing: the normal force peaks far above the weight"
    np.testing.assert_allclose(q_default, q_fine, atol=1e-4)
    assert peak_default == pytest.approx(peak_fine, rel=0.02)
