"""Fault and perturbation models (io/faults.py, config.PlantModelConfig): each one is applied as specified."""
import math

import numpy as np
import pytest

from rabbit_description.parameters import load_parameters
from rabbit_sim_bridge.config import SIM_BRIDGE, PlantModelConfig, perturbations
from rabbit_sim_bridge.io.encoders import absolute_counts
from rabbit_sim_bridge.io.sensors import SensorConfig
from rabbit_sim_bridge.plant.config import PlantConfig
from rabbit_sim_bridge.simulator import SimConfig, Simulator

P = load_parameters()
TWO_PI = 2 * math.pi


def stream(n=40, params=None, **sensor):
    """n samples (held zero torque from standing) with these sensor settings."""
    sim = Simulator(SimConfig(sensors=SensorConfig(**sensor)), params or P)
    out = []
    for k in range(n):
        out.append((sim.read_sensors(), sim.truth()))
        sim.apply_command(k, [0.0, 0.0, 0.0, 0.0])
        sim.step()
    return out


def torso_angle(r):
    return r.torso_counts * TWO_PI / P.torso_encoder_counts_per_rev


def test_no_fault_stream_identical():
    a, b = stream(), stream(fault_bias_rad=(0, 0, 0, 0, 0))
    assert [x[0] for x in a] == [x[0] for x in b]
    # the two above are the same (default) config; this one goes through the fault path (SensorSuite._read_faulty:
    # zero bias and drift added, a lost sample beyond the stream) and must read the same
    c = stream(fault_lost_sample_cycles=(10**6,), fault_switch="left_open", fault_switch_from_s=1e5)
    assert Simulator(SimConfig(sensors=SensorConfig(fault_lost_sample_cycles=(10**6,)))).sensors._faulty
    assert [x[0] for x in a] == [x[0] for x in c]


def test_bias_and_drift_and_noise():
    base = stream()
    bias = stream(fault_bias_rad=(0.05, 0.0, 0.0, 0.0, 0.0))
    for (r0, t), (r1, _) in zip(base, bias):
        assert r1.torso_counts == absolute_counts(t.q[2] + 0.05, P.torso_encoder_counts_per_rev)
        assert r1.joint_counts == r0.joint_counts
    drift = stream(fault_drift_rad_s=(0.0, 0.5, 0.0, 0.0, 0.0))
    for (r0, t), (r1, _) in zip(base, drift):
        assert r1.joint_counts[0] == absolute_counts(t.q[3] + 0.5 * r1.time_s, P.joint_encoder_counts_per_rev)
    assert drift[-1][0].motor_counts[0] != base[-1][0].motor_counts[0]   # the motor encoder sees it too
    n1 = stream(fault_noise_rad=(0.01, 0, 0, 0, 0), fault_seed=3)
    n2 = stream(fault_noise_rad=(0.01, 0, 0, 0, 0), fault_seed=3)
    n3 = stream(fault_noise_rad=(0.01, 0, 0, 0, 0), fault_seed=4)
    err = np.array([torso_angle(r) - t.q[2] for r, t in n1])
    assert [x[0] for x in n1] == [x[0] for x in n2] != [x[0] for x in n3]
    assert 0.004 < np.std(err) < 0.02


def test_stuck_switch_and_bounce():
    stuck = stream(fault_switch="left_open", fault_switch_from_s=0.015)
    for r, t in stuck:
        assert r.contact[0] == (t.in_contact[0] if r.time_s < 0.015 - 1e-12 else False)
        assert r.contact[1] == t.in_contact[1]
    # bounce: a touchdown (dropped from 1 cm) chatters for bounce_s
    sim = Simulator(SimConfig(sensors=SensorConfig(bounce_s=0.05, chatter_probability=0.5)))
    sim.reset(sim.standing_state(height_m=0.01))
    seen = []
    for k in range(120):
        r = sim.read_sensors()
        seen.append((r.contact, sim.truth().in_contact))
        sim.apply_command(k, [0.0] * 4)
        sim.step()
    assert any(c != t for c, t in seen)                  # readings differ from the truth during the bounce
    assert seen[-1][0] == seen[-1][1]


def test_lost_and_duplicated_samples():
    base = [r for r, _ in stream(n=12)]
    lost = [r for r, _ in stream(n=12, fault_lost_sample_cycles=(5,))]
    assert lost[5].joint_counts == base[4].joint_counts and lost[5].cycle == 5
    assert lost[6] == base[6] and lost[4] == base[4]
    dup = [r for r, _ in stream(n=12, fault_duplicate_sample_cycles=(5,))]
    assert dup[5].joint_counts == base[4].joint_counts and dup[6].joint_counts == base[5].joint_counts
    assert dup[7] == base[7] and dup[6].cycle == 6
    every = [r for r, _ in stream(n=12, fault_lost_sample_every=4)]
    assert every[4].motor_counts == base[3].motor_counts and every[8].motor_counts == base[7].motor_counts


def test_lost_encoder_counts():
    base = [r for r, _ in stream(n=12)]
    f = [r for r, _ in stream(n=12, fault_lost_count_joint="right_knee", fault_lost_count_at_s=0.006,
                              fault_lost_counts=7)]
    for a, b in zip(base, f):
        want = 7 if a.time_s >= 0.006 - 1e-12 else 0
        assert a.motor_counts[3] - b.motor_counts[3] == want
        assert a.motor_counts[:3] == b.motor_counts[:3] and a.joint_counts == b.joint_counts


def test_plant_model_perturbations():
    p = PlantModelConfig(plant_mass_scale_left_femur=1.2, plant_inertia_scale_right_tibia=0.8).apply(P)
    assert dict(p.leg_links)["left_femur"].mass_kg == pytest.approx(P.femur.mass_kg * 1.2)
    sim = Simulator(SimConfig(), p)
    m = sim.plant.rabbit.model
    assert m.inertias[m.getJointId("left_hip")].mass == pytest.approx(P.femur.mass_kg * 1.2)
    assert m.inertias[m.getJointId("right_hip")].mass == pytest.approx(P.femur.mass_kg)
    assert m.inertias[m.getJointId("right_knee")].inertia[1, 1] == pytest.approx(P.tibia.inertia_kgm2 * 0.8)
    assert sim.plant.rabbit.total_mass_kg == pytest.approx(P.total_mass_kg + 0.2 * P.femur.mass_kg)
    # a point mass: merged exactly; CoM scale; friction scale; ground height (boom pivot)
    q = PlantModelConfig(plant_point_mass_kg=2.0, plant_point_mass_link="torso", plant_point_mass_at_m=0.5,
                         plant_com_scale_torso=1.1, plant_friction_scale=0.5, plant_ground_height_m=0.02).apply(P)
    c = P.torso.com_offset_m * 1.1
    assert q.torso.mass_kg == pytest.approx(P.torso.mass_kg + 2.0)
    assert q.torso.com_offset_m == pytest.approx((P.torso.mass_kg * c + 2.0 * 0.5) / (P.torso.mass_kg + 2.0))
    assert q.hip_viscous_friction_nms == pytest.approx(0.5 * P.hip_viscous_friction_nms)
    assert q.boom_pivot_height_m == pytest.approx(P.boom_pivot_height_m - 0.02)
    assert q.fingerprint() != P.fingerprint() and PlantModelConfig().apply(P) is P
    a, b = stream(n=2)[0][0], stream(n=2, params=q)[0][0]
    assert a.boom_pitch_counts != b.boom_pitch_counts      # the measured hip height reads high
    assert perturbations(PlantModelConfig(plant_friction_scale=0.5), PlantConfig(ground="compliant"),
                         SensorConfig(fault_switch="left_open")) == {
        "plant_friction_scale": 0.5, "ground": "compliant", "fault_switch": "left_open"}


def test_bridge_declares_every_setting():
    names = set(SIM_BRIDGE.names())
    for n in ("fault_bias_rad", "fault_drift_rad_s", "fault_noise_rad", "fault_switch", "fault_lost_sample_cycles",
              "fault_duplicate_sample_cycles", "fault_lost_counts", "pushes", "initial_offset_rad",
              "plant_mass_scale_left_femur", "plant_com_scale_torso", "plant_point_mass_kg", "plant_friction_scale",
              "plant_ground_height_m", "ground", "friction_coefficient", "torque_limit_nm", "joint_friction",
              "bounce_s"):
        assert n in names
    cfgs = SIM_BRIDGE.build({"pushes": ["3:0.5:-80:0.1"], "fault_bias_rad": [0.0, 0.0, 0.0, 0.0, 0.01]})
    assert cfgs[SensorConfig].push_list[0].force_n == -80.0
    with pytest.raises(Exception):
        SensorConfig(pushes=("3:1.5:80:0.1",))


def test_perturbed_start_single_support_only():
    sim = Simulator(SimConfig(sensors=SensorConfig(initial_offset_rad=(0.02, 0, 0, 0, 0),
                                                   initial_offset_rad_s=(0, 0.1, 0, 0, 0))))
    st = sim.pinned_state(0, [0.0, -0.3, 0.3, 0.2, 0.5], [0.0] * 5)
    sim.reset(st)
    assert sim.plant.q[2] == pytest.approx(0.02) and sim.plant.v[3] == pytest.approx(0.1, abs=1e-9)
    with pytest.raises(Exception):
        sim.reset(sim.standing_state())
