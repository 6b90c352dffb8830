"""A zero-torque drop from a standing pose: free fall, a located double touchdown, the passive
collapse with its slips and lift-offs, the fall -- and never a foot below the ground."""
import math

import numpy as np
import pytest

from rabbit_description.parameters import load_parameters
from rabbit_sim_bridge.plant import HybridPlant, PlantConfig
from rabbit_sim_bridge.plant.states import standing_state

PERIOD_S = 0.0015
DROP_M = 0.05


@pytest.fixture(scope="module")
def drop():
    params = load_parameters()
    plant = HybridPlant(params, PlantConfig(joint_friction=False))  # rigid ground, passive frictionless joints
    q, v, contact = standing_state(plant.rabbit, stance_width_m=0.3, knee_rad=0.3, height_m=DROP_M)
    plant.reset(q, v, contact)
    data = plant.rabbit.create_data()
    events, lowest = [], np.inf
    for k in range(1, 1334):  # 2 s
        events += plant.step(np.zeros(4), k * PERIOD_S)
        lowest = min(lowest, float(plant.rabbit.foot_positions(data, plant.q)[:, 1].min()))
        if plant.fallen:
            break
    return params, plant, events, lowest


def test_drop_touchdown_is_located_to_well_under_a_period(drop):
    params, plant, events, _ = drop
    impacts = [e for e in events if e.kind == "impact"]
    assert {e.leg for e in impacts[:2]} == {0, 1}, "both feet of the symmetric stance strike together"
    expected_s = math.sqrt(2.0 * DROP_M / params.gravity_mps2)  # free fall of a rigid, unactuated robot
    for e in impacts[:2]:
        assert abs(e.time_s - expected_s) < 1e-6, f"touchdown at {e.time_s} s, free fall says {expected_s} s"
    assert 1e-6 < PERIOD_S / 100


def test_drop_never_puts_a_foot_below_the_ground(drop):
    _, _, _, lowest = drop
    assert lowest >= -1e-9


def test_drop_collapse_reports_slip_or_liftoff_and_then_a_fall(drop):
    _, plant, events, _ = drop
    kinds = [e.kind for e in events]
    first_impact = kinds.index("impact")
    after = kinds[first_impact + 2:]
    assert "slip" in after or "liftoff" in after, f"events: {[str(e) for e in events]}"
    assert kinds[-1] == "fall" and plant.fallen
    times = [e.time_s for e in events]
    assert times == sorted(times)
