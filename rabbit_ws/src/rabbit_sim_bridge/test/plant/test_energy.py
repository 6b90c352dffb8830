"""Energy: frictionless, torque-free motion conserves total energy (RK4 at the plant's default step)."""
import numpy as np

from rabbit_description.parameters import load_parameters
from rabbit_sim_bridge.plant import HybridPlant, PlantConfig
from rabbit_sim_bridge.plant.contact import ContactMode
from rabbit_sim_bridge.plant.integrator import rk4_step
from rabbit_sim_bridge.plant.states import pinned_state

PERIOD_S = 0.0015


def _total_energy(plant):
    ke, pe = plant.energies()
    return ke + pe


def test_flight_torque_free_conserves_total_energy_to_1e_6_over_1_s():
    plant = HybridPlant(load_parameters(), PlantConfig(joint_friction=False))
    rng = np.random.default_rng(7)
    q = plant.rabbit.standing_configuration(stance_width_m=0.2, knee_rad=0.4)
    q[1] = 2.5                      # well clear of the ground for the whole second
    v = np.concatenate([[0.3, 4.905, 2.0], rng.normal(0.0, 5.0, 4)])  # rises and comes back in ~1 s
    plant.reset(q, v, (False, False))
    e0 = _total_energy(plant)
    _, v_com = plant.rabbit.center_of_mass(plant.rabbit.create_data(), q, v)
    internal_ke = plant.energies()[0] - 0.5 * plant.rabbit.total_mass_kg * float(v_com @ v_com)
    worst = 0.0
    for k in range(1, 667):
        events = plant.step(np.zeros(4), k * PERIOD_S)
        assert events == ()
        worst = max(worst, abs(_total_energy(plant) - e0))
    assert worst <= 1e-6 * abs(e0), f"energy drift {worst:.3e} J of {e0:.1f} J"
    assert internal_ke > 10.0, "the links must move relative to each other (not a rigid free fall)"
    assert np.max(np.abs(plant.q[2:] - q[2:])) > 1.0


def test_pinned_single_support_torque_free_conserves_total_energy_to_1e_6_over_1_s():
    """The plant's single-support scheme (its RK4 stages with the stance foot pinned, seed eq. 3,
    and its drift projection each period) over a full second of a passive collapse. The ground
    is left out so the unactuated robot may fall through it for the whole second."""
    params = load_parameters()
    plant = HybridPlant(params, PlantConfig(joint_friction=False))
    dyn, rabbit = plant.dynamics, plant.rabbit
    q, v, contact = pinned_state(rabbit, 0, [0.1, -0.3, 0.3, 0.2, 0.6], [0.4, 0.5, -0.3, -1.0, 0.8])
    mode = ContactMode.from_contact(contact)
    anchors = (rabbit.foot_position(rabbit.create_data(), q, 0)[0], 0.0)
    data = rabbit.create_data()
    tau = np.zeros(7)

    def accel(qq, vv):
        return dyn.stage_acceleration(qq, vv, tau, mode)

    def energy(qq, vv):
        return rabbit.kinetic_energy(data, qq, vv) + rabbit.potential_energy(data, qq)

    e0 = energy(q, v)
    worst, max_speed, projections = 0.0, 0.0, 0
    h = PERIOD_S / plant.config.rigid_substeps
    for _ in range(667 * plant.config.rigid_substeps):
        q, v = rk4_step(q, v, accel(q, v), h, accel)
        pos, vel = dyn.drift(dyn.evaluate(q, v), mode, anchors)
        if max(pos, vel) > plant.config.drift_tolerance_m:
            q, v, _ = dyn.project(q, v, mode, anchors)
            projections += 1
        worst = max(worst, abs(energy(q, v) - e0))
        max_speed = max(max_speed, float(np.max(np.abs(v[2:]))))
    assert worst <= 1e-6 * abs(e0), f"energy drift {worst:.3e} J of {e0:.1f} J"
    foot = rabbit.foot_position(data, q, 0)
    np.testing.assert_allclose(foot, [anchors[0], 0.0], atol=1e-9)
    assert max_speed > 3.0, "the passive robot must really collapse"
