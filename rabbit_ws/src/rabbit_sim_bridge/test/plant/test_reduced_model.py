"""The plant's seven-DOF constrained dynamics (seed eqs. 1, 3) against an independent five-DOF
pinned-foot Lagrangian (seed eq. 4), derived here with sympy from the link parameters alone."""
import math

import numpy as np
import pytest
import sympy as sp

from rabbit_description.dynamics import constrained_dynamics
from rabbit_description.parameters import load_parameters
from rabbit_sim_bridge.plant import HybridPlant, PlantConfig
from rabbit_sim_bridge.plant.contact import ContactMode


def _five_dof_model(p, stance):
    """Pinned-foot model with foot ``stance`` at the origin, by Kane's method: each body's CoM
    Jacobian J_b and bias Jdot_b thd are derived symbolically from the link geometry, then

        D = sum m J_b^T J_b + I J_w^T J_w (+ rotor inertia),  h = sum m J_b^T (Jdot_b thd + g e_z)

    (J_w is constant: absolute link angles are linear in the coordinates).
    Coordinates: (pitch, left_hip, left_knee, right_hip, right_knee), relative angles as in
    docs/CONVENTIONS.md; a link hanging at absolute angle a points along (-sin a, -cos a).
    """
    th = sp.symbols("p h0 k0 h1 k1")
    dth = sp.symbols("dp dh0 dk0 dh1 dk1")
    qv, dqv = sp.Matrix(th), sp.Matrix(dth)
    pitch, hips, knees = th[0], (th[1], th[3]), (th[2], th[4])
    lf, lt = p.femur.length_m, p.tibia.length_m
    ct, cf, cs = p.torso.com_offset_m, p.femur.com_offset_m, p.tibia.com_offset_m
    down = lambda a: sp.Matrix([-sp.sin(a), -sp.cos(a)])  # noqa: E731
    af = [pitch + hips[i] for i in (0, 1)]
    at = [pitch + hips[i] + knees[i] for i in (0, 1)]
    hip = -(lf * down(af[stance]) + lt * down(at[stance]))      # stance foot at (0, 0), seed eq. (2)
    bodies = [(p.torso.mass_kg, p.torso.inertia_kgm2, hip + ct * sp.Matrix([sp.sin(pitch), sp.cos(pitch)]), pitch)]
    for i in (0, 1):
        knee = hip + lf * down(af[i])
        bodies.append((p.femur.mass_kg, p.femur.inertia_kgm2, hip + cf * down(af[i]), af[i]))
        bodies.append((p.tibia.mass_kg, p.tibia.inertia_kgm2, knee + cs * down(at[i]), at[i]))

    def f(e):
        return sp.lambdify([th, dth], e, "numpy")

    def bias(J):
        return sum((sp.diff(J, th[k]) * dth[k] for k in range(len(th))), sp.zeros(*J.shape)) * dqv

    links = []
    for m, inertia, c, a in bodies:
        Jc = c.jacobian(qv)
        Jw = np.array(sp.Matrix([a]).jacobian(qv), dtype=float)
        links.append((m, inertia, f(Jc), f(bias(Jc)), Jw))
    mass = sum(b[0] for b in bodies)
    g = p.gravity_mps2
    rotor = np.diag([0.0] + [p.reflected_rotor_inertia_kgm2] * 4)

    def dynamics(x, dx):
        D, h = rotor.copy(), np.zeros(5)
        for m, inertia, Jc_fn, bias_fn, Jw in links:
            Jc = np.array(Jc_fn(x, dx), dtype=float)
            b = np.array(bias_fn(x, dx), dtype=float).ravel()
            D += m * Jc.T @ Jc + inertia * Jw.T @ Jw
            h += m * Jc.T @ (b + np.array([0.0, g]))
        return D, h

    def com_acceleration(x, dx, ddx):
        return sum(m * (np.array(Jc_fn(x, dx), dtype=float) @ ddx + np.array(bias_fn(x, dx), dtype=float).ravel())
                   for m, _, Jc_fn, bias_fn, _ in links) / mass

    return {"dynamics": dynamics, "com_acceleration": com_acceleration, "hip": f(hip),
            "hip_vel": f(hip.jacobian(qv) * dqv), "mass": float(mass)}


@pytest.fixture(scope="module")
def params():
    return load_parameters()


@pytest.fixture(scope="module")
def reduced(params):
    return {leg: _five_dof_model(params, leg) for leg in (0, 1)}


@pytest.mark.parametrize("stance", [0, 1])
def test_pinned_seven_dof_dynamics_match_an_independent_five_dof_lagrangian(params, reduced, stance):
    plant = HybridPlant(params, PlantConfig(joint_friction=False))
    dyn = plant.dynamics
    ref_data = plant.rabbit.create_data()
    mode = ContactMode.from_contact((stance == 0, stance == 1))
    model = reduced[stance]
    rng = np.random.default_rng(1000 + stance)
    for _ in range(20):
        th = rng.uniform(-1.2, 1.2, 5)
        dth = rng.normal(0.0, 2.0, 5)
        u = rng.normal(0.0, 40.0, 4)
        # Five-DOF: D(th) thdd + C(th, thd) thd + G(th) = B u   (seed eq. 4), B selects the four joints.
        D, h = model["dynamics"](th, dth)
        thdd = np.linalg.solve(D, np.concatenate([[0.0], u]) - h)
        # Reaction at the stance foot from Newton on the whole robot: F = m (a_com - g).
        force_ref = model["mass"] * (model["com_acceleration"](th, dth, thdd) + np.array([0.0, params.gravity_mps2]))
        # Seven-DOF with the foot pinned, the plant's fast path and the shared reference.
        q = np.concatenate([np.array(model["hip"](th, dth), dtype=float).ravel(), th])
        v = np.concatenate([np.array(model["hip_vel"](th, dth), dtype=float).ravel(), dth])
        tau = np.concatenate([np.zeros(3), u])
        terms = dyn.evaluate(q, v)
        qdd, forces = dyn.solve(terms, tau, mode)
        np.testing.assert_allclose(terms.foot_position(stance), [0.0, 0.0], atol=1e-12)
        np.testing.assert_allclose(qdd[2:], thdd, rtol=1e-8, atol=1e-8)
        np.testing.assert_allclose(dyn.stage_acceleration(q, v, tau, mode), qdd, rtol=1e-12, atol=1e-10)
        np.testing.assert_allclose(forces[stance], force_ref, rtol=1e-8, atol=1e-7)
        np.testing.assert_array_equal(forces[1 - stance], [0.0, 0.0])
        qdd_ref, f_ref = constrained_dynamics(plant.rabbit, ref_data, q, v, tau, [stance])
        np.testing.assert_allclose(qdd, qdd_ref, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(forces[stance], f_ref[0], rtol=1e-9, atol=1e-8)


def test_double_support_and_flight_match_the_shared_constrained_dynamics(params):
    plant = HybridPlant(params, PlantConfig(joint_friction=False))
    dyn = plant.dynamics
    ref = plant.rabbit.create_data()
    rng = np.random.default_rng(5)
    for legs in ([0, 1], []):
        mode = ContactMode.from_contact((0 in legs, 1 in legs))
        for _ in range(10):
            q = np.concatenate([rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi, 5)])
            v = rng.normal(0.0, 2.0, 7)
            tau = np.concatenate([rng.normal(0, 20, 3), rng.normal(0, 40, 4)])
            qdd, forces = dyn.solve(dyn.evaluate(q, v), tau, mode)
            qdd_ref, f_ref = constrained_dynamics(plant.rabbit, ref, q, v, tau, legs)
            np.testing.assert_allclose(qdd, qdd_ref, rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(dyn.stage_acceleration(q, v, tau, mode), qdd_ref, rtol=1e-9, atol=1e-9)
            if legs:
                np.testing.assert_allclose(forces, f_ref, rtol=1e-9, atol=1e-7)
