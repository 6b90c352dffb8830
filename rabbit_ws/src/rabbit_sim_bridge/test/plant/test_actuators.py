"""Actuators: saturation flags, gear friction that opposes motion and only dissipates."""
import numpy as np

from rabbit_description.parameters import load_parameters
from rabbit_sim_bridge.plant import HybridPlant, JointFriction, PlantConfig, saturate


def test_saturation_clips_to_the_limit_and_flags_the_clipped_joints():
    sat = saturate(np.array([151.0, -150.0, -300.0, 12.5]), 150.0)
    assert sat.effort_nm == (150.0, -150.0, -150.0, 12.5)
    assert sat.saturated == (True, False, True, False)
    assert sat.saturated_joints == ("left_hip", "right_hip")


def test_gear_friction_opposes_motion_is_continuous_through_zero_and_bounded_by_the_ijrr_law():
    params = load_parameters()
    friction = JointFriction(params, enabled=True, smoothing_radps=0.05)
    fv, fs = np.array(params.viscous_friction_nms), np.array(params.coulomb_friction_nm)
    for w in np.linspace(-3.0, 3.0, 61):
        vel = np.full(4, w)
        tau = friction.torque(vel)
        assert np.all(tau * w >= 0.0), "friction torque points along the velocity (it is subtracted)"
        assert np.all(np.abs(tau) <= fv * abs(w) + fs + 1e-12)
    # Continuous at zero, and close to F_v w + F_s sgn(w) away from it (IJRR Table 1).
    assert np.all(np.abs(friction.torque(np.full(4, 1e-9))) < 1e-5)
    np.testing.assert_allclose(friction.torque(np.full(4, 2.0)), 2.0 * fv + fs, rtol=1e-3)
    # The generalized force the dynamics use is the motor torque minus this friction.
    v = np.array([0.1, -0.2, 0.3, 0.7, -0.4, 0.05, -1.5])
    motor = (1.0, 2.0, 0.0, 10.0, -5.0, 3.0, 0.5)
    expected = np.array(motor)
    expected[3:] -= friction.torque(v[3:])
    np.testing.assert_allclose(friction.generalized_force(motor, v), expected, rtol=0, atol=1e-12)
    off = JointFriction(params, enabled=False, smoothing_radps=0.05)
    np.testing.assert_array_equal(off.torque(v[3:]), 0.0)


def test_gear_friction_only_dissipates_energy_in_torque_free_flight():
    plant = HybridPlant(load_parameters(), PlantConfig(joint_friction=True))
    q = plant.rabbit.standing_configuration(stance_width_m=0.2, knee_rad=0.4)
    q[1] = 2.0
    v = np.array([0.0, 2.0, 1.0, 3.0, -2.0, -3.0, 2.5])
    plant.reset(q, v, (False, False))
    energies = [sum(plant.energies())]
    for k in range(1, 201):
        plant.step(np.zeros(4), k * 0.0015)
        energies.append(sum(plant.energies()))
    drops = np.diff(energies)
    assert np.all(drops <= 1e-9), "friction never adds energy"
    assert energies[0] - energies[-1] > 1.0, "and it does take energy out"
    # With friction on, joint_effort (what reaches the joints) is the motor torque minus the friction.
    np.testing.assert_allclose(plant.joint_effort(), -plant.joint_friction.torque(plant.v[3:]))


def test_plant_torque_limit_follows_the_setting_else_the_parameter_file():
    plant = HybridPlant(load_parameters(), PlantConfig(torque_limit_nm=35.0))
    assert plant.torque_limit_nm == 35.0
    assert HybridPlant(load_parameters()).torque_limit_nm == load_parameters().torque_limit_nm
