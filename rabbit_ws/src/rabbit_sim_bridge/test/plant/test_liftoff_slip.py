"""Lift-off and slip on rigid ground: reported as events, located inside the period, never clamped."""
import numpy as np
import pytest

from rabbit_description.parameters import load_parameters
from rabbit_sim_bridge.plant import HybridPlant, PlantConfig
from rabbit_sim_bridge.plant.contact import FootMode
from rabbit_sim_bridge.plant.states import standing_state

PERIOD_S = 0.0015


@pytest.fixture(scope="module")
def pushed(standing_torques):
    """Standing with gravity-compensating torques, pushed forward and up at the hip (60, 100) N."""
    plant = HybridPlant(load_parameters(), PlantConfig(joint_friction=False))
    q, v, contact = standing_state(plant.rabbit, stance_width_m=0.35, knee_rad=0.3)
    plant.reset(q, v, contact)
    u, _ = standing_torques(plant.rabbit, q)
    plant.set_push(np.array([60.0, 100.0]), 0.0, 1.0)
    data = plant.rabbit.create_data()
    samples = []
    for k in range(1, 320):
        events = plant.step(u, k * PERIOD_S)
        samples.append((k, events, plant.forces, plant.rabbit.foot_positions(data, plant.q), plant.mode))
    return samples


def test_rear_foot_slips_when_the_push_leaves_the_friction_cone_and_really_slides(pushed):
    first_events = pushed[0][1]
    slip = [e for e in first_events if e.kind == "slip"]
    assert [e.leg for e in slip] == [1] and slip[0].time_s == 0.0   # the push starts with the period
    assert pushed[0][4].feet[1] is FootMode.SLIDE
    # Sliding: the friction force sits on the cone's edge and the foot moves along the ground.
    k, _, forces, feet, mode = pushed[100]
    assert mode.feet[1] is FootMode.SLIDE
    assert abs(forces[1, 0]) == pytest.approx(0.6 * forces[1, 1], rel=1e-12)
    assert abs(feet[1, 0] - pushed[0][3][1, 0]) > 1e-4 and feet[1, 1] == pytest.approx(0.0, abs=1e-9)


def test_rear_foot_lifts_off_where_its_normal_force_reaches_zero_inside_a_period(pushed):
    hits = [(k, e) for k, events, *_ in pushed for e in events if e.kind == "liftoff"]
    assert hits, "the unloaded rear foot must lift off"
    k, e = hits[0]
    assert e.leg == 1
    period_index = e.time_s / PERIOD_S
    assert k - 1 < period_index < k and period_index - (k - 1) > 1e-6, "located inside the period"
    before = next(s for s in pushed if s[0] == k - 1)
    assert 0.0 < before[2][1, 1] < 5.0, "the normal force was small and still positive at the last sample"
    # After lift-off the foot rises (no chatter back into the ground).
    later = [s for s in pushed if k < s[0] <= k + 20]
    assert all(s[4].feet[1] is FootMode.FREE for s in later)
    assert later[-1][3][1, 1] > later[0][3][1, 1] > 0.0
