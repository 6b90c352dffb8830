"""The RABBIT model: geometry and mass facts, and Pinocchio against an independent Lagrangian."""
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp

from rabbit_description.model import LEFT, RIGHT, RabbitModel, installed_urdf_path, load_installed_model
from rabbit_description.parameters import load_parameters


@pytest.fixture(scope="module")
def rabbit():
    return RabbitModel()


def test_total_mass_is_32_kg(rabbit):
    assert rabbit.total_mass_kg == pytest.approx(32.0, abs=1e-12)
    assert rabbit.params.total_mass_kg == pytest.approx(32.0, abs=1e-12)


def test_upright_geometry_hip_0p80_torso_tip_1p425(rabbit):
    data = rabbit.create_data()
    q = rabbit.standing_configuration()
    assert q[1] == pytest.approx(0.80, abs=1e-12)
    feet = rabbit.foot_positions(data, q)
    np.testing.assert_allclose(feet, [[0.0, 0.0], [0.0, 0.0]], atol=1e-12)
    tip = rabbit.torso_tip_position(data, q)
    np.testing.assert_allclose(tip, [0.0, 1.425], atol=1e-12)


def test_link_com_positions_match_the_parameter_file(rabbit):
    p = rabbit.params
    data = rabbit.create_data()
    q = np.zeros(7)
    q[1] = 0.8
    pin.forwardKinematics(rabbit.model, data, q)
    expected_z = {
        "torso": 0.8 + p.torso.com_offset_m,
        "left_femur": 0.8 - p.femur.com_offset_m,
        "right_femur": 0.8 - p.femur.com_offset_m,
        "left_tibia": 0.8 - p.femur.length_m - p.tibia.com_offset_m,
        "right_tibia": 0.8 - p.femur.length_m - p.tibia.com_offset_m,
    }
    for body, z in expected_z.items():
        jid = rabbit.model.getJointId({"torso": "base_pitch"}.get(body, body.replace("femur", "hip").replace("tibia", "knee")))
        com_world = data.oMi[jid].act(rabbit.model.inertias[jid].lever)
        assert com_world[2] == pytest.approx(z, abs=1e-12), body
        assert com_world[0] == pytest.approx(0.0, abs=1e-12), body
    # Whole-robot CoM from the parameters.
    zc = (p.torso.mass_kg * expected_z["torso"] + 2 * p.femur.mass_kg * expected_z["left_femur"]
          + 2 * p.tibia.mass_kg * expected_z["left_tibia"]) / 32.0
    assert rabbit.center_of_mass(data, q)[1] == pytest.approx(zc, abs=1e-12)


def test_left_and_right_legs_are_identical(rabbit):
    m = rabbit.model
    for a, b in (("left_hip", "right_hip"), ("left_knee", "right_knee")):
        ia, ib = m.getJointId(a), m.getJointId(b)
        assert m.inertias[ia].mass == m.inertias[ib].mass
        np.testing.assert_array_equal(m.inertias[ia].lever, m.inertias[ib].lever)
        np.testing.assert_array_equal(m.inertias[ia].inertia, m.inertias[ib].inertia)
        np.testing.assert_array_equal(m.jointPlacements[ia].translation, m.jointPlacements[ib].translation)
        assert m.armature[m.joints[ia].idx_v] == m.armature[m.joints[ib].idx_v]
    # Mirror symmetry of the dynamics: swapping legs permutes the mass matrix.
    data = rabbit.create_data()
    rng = np.random.default_rng(3)
    q = rng.uniform(-1, 1, 7)
    qs = q[[0, 1, 2, 5, 6, 3, 4]]
    P = np.eye(7)[[0, 1, 2, 5, 6, 3, 4]]
    np.testing.assert_allclose(rabbit.mass_matrix(data, qs), P @ rabbit.mass_matrix(data, q) @ P.T, atol=1e-12)


def test_installed_urdf_loaded_by_plain_pinocchio_gives_32_kg_and_upright_geometry():
    from ament_index_python.packages import get_package_share_directory
    path = installed_urdf_path()
    # the installed file (share/rabbit_description/urdf), not the source tree's fallback
    assert path == Path(get_package_share_directory("rabbit_description")) / "urdf" / "rabbit.urdf"
    model = pin.buildModelFromUrdf(str(path))
    assert sum(i.mass for i in model.inertias) == pytest.approx(32.0, abs=1e-12)
    data = model.createData()
    q = np.zeros(model.nq)
    q[1] = 0.8
    pin.framesForwardKinematics(model, data, q)
    assert data.oMf[model.getFrameId("torso_tip")].translation[2] == pytest.approx(1.425, abs=1e-12)
    assert data.oMf[model.getFrameId("left_foot")].translation[2] == pytest.approx(0.0, abs=1e-12)
    loaded = load_installed_model()
    assert loaded.total_mass_kg == pytest.approx(32.0)


def test_checked_in_urdf_is_the_generator_output():
    from pathlib import Path
    from rabbit_description.urdf import generate_urdf
    src = Path(__file__).resolve().parent.parent / "urdf" / "rabbit.urdf"
    assert src.read_text() == generate_urdf(load_parameters()), (
        "urdf/rabbit.urdf is stale: regenerate with `python -m rabbit_description.urdf > urdf/rabbit.urdf`")


# ---- Pinocchio against an independent derivation of the planar five-link Lagrangian ----

def _symbolic_model(p):
    """D(q) and G(q) of the planar robot from its Lagrangian, derived with sympy from scratch."""
    x, z, pt, h1, k1, h2, k2 = q = sp.symbols("x z pt h1 k1 h2 k2")
    dq = sp.symbols("dx dz dpt dh1 dk1 dh2 dk2")
    g = p.gravity_mps2
    lf, ct, cf, cs = p.femur.length_m, p.torso.com_offset_m, p.femur.com_offset_m, p.tibia.com_offset_m
    bodies = []  # (mass, inertia, com position (x, z), absolute angle)
    bodies.append((p.torso.mass_kg, p.torso.inertia_kgm2, (x + ct * sp.sin(pt), z + ct * sp.cos(pt)), pt))
    for h, k in ((h1, k1), (h2, k2)):
        af = pt + h
        at = pt + h + k
        knee = (x - lf * sp.sin(af), z - lf * sp.cos(af))
        bodies.append((p.femur.mass_kg, p.femur.inertia_kgm2, (x - cf * sp.sin(af), z - cf * sp.cos(af)), af))
        bodies.append((p.tibia.mass_kg, p.tibia.inertia_kgm2, (knee[0] - cs * sp.sin(at), knee[1] - cs * sp.cos(at)), at))
    T = 0
    V = 0
    for m, I, (cx, cz), a in bodies:
        vx = sum(sp.diff(cx, qi) * dqi for qi, dqi in zip(q, dq))
        vz = sum(sp.diff(cz, qi) * dqi for qi, dqi in zip(q, dq))
        w = sum(sp.diff(a, qi) * dqi for qi, dqi in zip(q, dq))
        T += sp.Rational(1, 2) * m * (vx**2 + vz**2) + sp.Rational(1, 2) * I * w**2
        V += m * g * cz
    Jr = p.reflected_rotor_inertia_kgm2
    for dqi in dq[3:]:
        T += sp.Rational(1, 2) * Jr * dqi**2
    D = sp.Matrix([[sp.diff(T, a, b) for b in dq] for a in dq])
    G = sp.Matrix([sp.diff(V, qi) for qi in q])
    return sp.lambdify([q], D, "numpy"), sp.lambdify([q], G, "numpy")


def test_pinocchio_mass_matrix_and_gravity_match_an_independent_lagrangian(rabbit):
    D_fn, G_fn = _symbolic_model(rabbit.params)
    data = rabbit.create_data()
    rng = np.random.default_rng(20031001)
    for _ in range(25):
        q = np.concatenate([rng.uniform(-2, 2, 2), rng.uniform(-math.pi, math.pi, 5)])
        D_ref = np.array(D_fn(q), dtype=float)
        G_ref = np.array(G_fn(q), dtype=float).ravel()
        np.testing.assert_allclose(rabbit.mass_matrix(data, q), D_ref, rtol=0, atol=1e-9)
        np.testing.assert_allclose(rabbit.gravity(data, q), G_ref, rtol=0, atol=1e-9)


def test_virtual_leg_angle_and_angular_momentum_definitions(rabbit):
    data = rabbit.create_data()
    q = rabbit.standing_configuration(stance_width_m=0.3, knee_rad=0.2)
    # Left foot is ahead of the hip: theta of the left leg is negative, the right positive.
    tl = rabbit.virtual_leg_angle(data, q, LEFT)
    tr = rabbit.virtual_leg_angle(data, q, RIGHT)
    assert tl < 0 < tr and tl == pytest.approx(-tr, abs=1e-12)
    # Rotating the whole robot rigidly about the left foot at rate w: theta_dot = w and
    # sigma = w * (inertia about the foot), which must be positive.
    foot = rabbit.foot_position(data, q, LEFT)
    w = 0.7
    v = np.zeros(7)
    r = np.array([q[0] - foot[0], q[1] - foot[1]])
    v[0], v[1], v[2] = w * r[1], -w * r[0], w  # rotation about +y: (x, z) -> (z, -x) * w
    vf = rabbit.foot_velocity(data, q, v, LEFT)
    np.testing.assert_allclose(vf, 0.0, atol=1e-12)
    theta, theta_dot = rabbit.virtual_leg_angle_rate(data, q, v, LEFT)
    assert theta_dot == pytest.approx(w, rel=1e-12)
    sigma = rabbit.angular_momentum_about_foot(data, q, v, LEFT)
    # Independent: sum over bodies of m (r x v)_y + I w, with v = w x r.
    pin.forwardKinematics(rabbit.model, data, q)
    expected = 0.0
    for jid in range(1, rabbit.model.njoints):
        I = rabbit.model.inertias[jid]
        c = data.oMi[jid].act(I.lever)
        rx, rz = c[0] - foot[0], c[2] - foot[1]
        expected += I.mass * w * (rx * rx + rz * rz)
        expected += I.inertia[1, 1] * w if I.mass > 0 else 0.0
    assert sigma == pytest.approx(expected, rel=1e-12)
