"""Rigid impact (seed eq. 5): momentum about the striking foot, zero foot velocity, energy lost."""
import numpy as np
import pytest

from rabbit_description.parameters import load_parameters
from rabbit_sim_bridge.plant import HybridPlant, PlantConfig
from rabbit_sim_bridge.plant.contact import ContactMode, FootMode
from rabbit_sim_bridge.plant.impact import resolve_impact
from rabbit_sim_bridge.plant.states import pinned_state


@pytest.fixture(scope="module")
def plant():
    return HybridPlant(load_parameters(), PlantConfig(joint_friction=False))


def _heel_strike_states(plant, n, seed, *, max_vx_over_vz=1.0):
    """Pre-impact states at the end of a step: stance right behind, the left foot striking ahead,
    moving down (0.05-1 m/s) and less fast horizontally (|vx| < max_vx_over_vz |vz|), the hip
    moving forward."""
    rabbit = plant.rabbit
    data = rabbit.create_data()
    rng = np.random.default_rng(seed)
    q_both = rabbit.standing_configuration(stance_width_m=0.4, knee_rad=0.25, pitch_rad=0.1)
    angles = q_both[2:]
    out = []
    while len(out) < n:
        rates = np.concatenate([[rng.uniform(-0.5, 0.5)], rng.normal(0.0, 1.5, 4)])
        q, v, contact = pinned_state(rabbit, 1, angles, rates)
        vx, vz = rabbit.foot_velocity(data, q, v, 0)
        if (abs(rabbit.foot_position(data, q, 0)[1]) < 1e-12 and -1.0 < vz < -0.05
                and abs(vx) < max_vx_over_vz * abs(vz) and v[0] > 0):
            out.append((q, v))
    return out


def test_impact_conserves_angular_momentum_about_the_striking_foot_and_stops_it(plant):
    rabbit = plant.rabbit
    data = rabbit.create_data()
    before = ContactMode((FootMode.FREE, FootMode.STICK))
    single = 0
    for q, v_minus in _heel_strike_states(plant, 25, seed=11):
        out = resolve_impact(rabbit, data, q, v_minus, [0], before, mu=1e6)  # no slip: the seed's impact
        v_plus = out.v_plus
        ke_minus = rabbit.kinetic_energy(data, q, v_minus)
        ke_plus = rabbit.kinetic_energy(data, q, v_plus)
        # The striking foot is at rest after the impact, and the impact dissipates.
        np.testing.assert_allclose(rabbit.foot_velocity(data, q, v_plus, 0), [0.0, 0.0], atol=1e-12)
        assert ke_plus <= ke_minus + 1e-12
        assert out.impulse[0, 1] > 0.0, "the ground pushes the striking foot up"
        foot = rabbit.foot_position(data, q, 0)
        sigma_minus = rabbit.angular_momentum_about(data, q, v_minus, foot)
        sigma_plus = rabbit.angular_momentum_about(data, q, v_plus, foot)
        if out.lifted == (1,):
            # The former stance foot leaves with an upward velocity; the only impulse acts at the striking
            # foot, so the angular momentum about it is unchanged.
            assert rabbit.foot_velocity(data, q, v_plus, 1)[1] >= 0.0
            assert sigma_plus == pytest.approx(sigma_minus, rel=1e-10, abs=1e-10)
            single += 1
        else:
            # Both feet stay: both normal impulses are compressive and both feet are at rest.
            assert out.mode.feet == (FootMode.STICK, FootMode.STICK)
            assert np.all(out.impulse[:, 1] >= -1e-9)
            np.testing.assert_allclose(rabbit.foot_velocity(data, q, v_plus, 1), [0.0, 0.0], atol=1e-12)
    assert single >= 5, "enough of the seed's case (stance foot lifting off) must be exercised"


def test_impact_outside_the_friction_cone_leaves_the_foot_sliding_with_the_impulse_on_the_cone(plant):
    rabbit = plant.rabbit
    data = rabbit.create_data()
    before = ContactMode((FootMode.FREE, FootMode.STICK))
    mu = 0.1
    slid = 0
    for q, v_minus in _heel_strike_states(plant, 25, seed=12, max_vx_over_vz=10.0):
        out = resolve_impact(rabbit, data, q, v_minus, [0], before, mu=mu)
        vel = rabbit.foot_velocity(data, q, out.v_plus, 0)
        assert vel[1] == pytest.approx(0.0, abs=1e-12), "no rebound"
        assert rabbit.kinetic_energy(data, q, out.v_plus) <= rabbit.kinetic_energy(data, q, v_minus) + 1e-12
        i_t, i_n = out.impulse[0]
        assert i_n >= 0.0
        if out.slipping:
            assert out.slipping == (0,) and out.mode.feet[0] is FootMode.SLIDE
            assert abs(i_t) == pytest.approx(mu * i_n, rel=1e-12), "the impulse lies on the cone's edge"
            assert vel[0] * i_t <= 0.0, "the foot slides against the friction impulse"
            slid += 1
        else:
            assert abs(i_t) <= mu * i_n
            assert vel[0] == pytest.approx(0.0, abs=1e-12)
    assert slid >= 3


def test_plant_touchdown_applies_the_impact_at_the_located_instant(plant):
    """Through the plant: a foot 2 mm above the ground moving down strikes inside the period."""
    rabbit = plant.rabbit
    data = rabbit.create_data()
    q_both = rabbit.standing_configuration(stance_width_m=0.4, knee_rad=0.25, pitch_rad=0.1)
    angles = q_both[2:].copy()
    angles[1] -= 0.005  # left femur a little further forward: the left foot is just above the ground
    q, v, contact = pinned_state(rabbit, 1, angles, [0.8, -0.5, 0.3, 0.6, -0.4])
    z0 = rabbit.foot_position(data, q, 0)[1]
    vz0 = rabbit.foot_velocity(data, q, v, 0)[1]
    assert 0.0 < z0 < 0.005 and vz0 < 0.0
    plant.reset(q, v, contact)
    events = []
    for k in range(1, 40):
        events += plant.step(np.zeros(4), k * 0.0015)
        if any(e.kind == "impact" for e in events):
            break
    impact = [e for e in events if e.kind == "impact"]
    assert [e.leg for e in impact] == [0]
    assert plant.mode.feet[0] is not FootMode.FREE
    np.testing.assert_allclose(rabbit.foot_velocity(data, plant.q, plant.v, 0)[1], 0.0, atol=1e-9)
    assert rabbit.foot_position(data, plant.q, 0)[1] == pytest.approx(0.0, abs=1e-12)
    assert impact[0].time_s < 39 * 0.0015


@pytest.mark.parametrize("mu", [1e6, 0.7, 0.2, 0.05])
def test_the_first_choice_shortcut_picks_what_the_full_rule_picks(plant, mu):
    """resolve_impact solves only the rule's first choice (the striking foot sticks, the other leaves)
    when it is consistent; the full enumeration (every contact set, then lcp.choose) must pick the very
    same set with the same impulses, bit for bit -- and low friction makes the first choice
    inconsistent often enough that the fallback is exercised too."""
    from rabbit_sim_bridge.plant import complementarity as lcp
    rabbit = plant.rabbit
    data = rabbit.create_data()
    before = ContactMode((FootMode.FREE, FootMode.STICK))
    tol = lcp.Tolerances()
    firsts = 0
    for q, v_minus in _heel_strike_states(plant, 40, seed=11, max_vx_over_vz=3.0):
        out = resolve_impact(rabbit, data, q, v_minus, [0], before, mu=mu)
        M = rabbit.mass_matrix(data, q)
        E = np.vstack([rabbit.foot_jacobian(data, q, leg) for leg in (0, 1)])
        A = E @ np.linalg.solve(M, E.T)
        current = ContactMode((FootMode.STICK, FootMode.STICK))
        full = lcp.choose(lcp.velocity_modes(A, E @ v_minus, (0, 1), current, mu, tol),
                          ContactMode((FootMode.STICK, FootMode.FREE)))
        assert full is not None
        assert out.mode == full.mode
        assert out.impulse.tobytes() == full.forces.tobytes()
        firsts += full.mode == ContactMode((FootMode.STICK, FootMode.FREE))
    if mu >= 0.7:
        assert firsts > 30            # the seed's impact, the common case
    if mu <= 0.05:
        assert firsts < 40            # some strikes slide: the fallback picked them
