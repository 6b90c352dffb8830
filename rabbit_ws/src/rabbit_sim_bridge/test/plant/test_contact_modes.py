"""Contact-mode selection on rigid ground: the complementarity problem with Coulomb friction.

Two situations the walking graph met, where no set of sticking and free feet is consistent,
must become slip (events), never an error; and Painleve's jam (no mode at all) is resolved by
a tangential impact. After each: no foot below the ground, forces inside the friction cone,
friction opposing the slip, and the mechanical energy never rising by more than the work the
motors and the push put in.
"""
import numpy as np
import pytest

from rabbit_description.parameters import load_parameters
from rabbit_sim_bridge.plant import HybridPlant, InitialStateError, PlantConfig
from rabbit_sim_bridge.plant import complementarity as lcp
from rabbit_sim_bridge.plant.contact import ContactMode, FootMode
from rabbit_sim_bridge.plant.states import pinned_state, standing_state

PERIOD_S = 0.0015
MU = 0.6
STICK, SLIDE, FREE = FootMode.STICK, FootMode.SLIDE, FootMode.FREE


def _modes_at(plant, u, push=(0.0, 0.0)):
    """Every acceleration-level mode of the grounded feet at the plant's state with torques ``u``:
    {(feet, dirs): Candidate} (the feet at rest; the plant is not advanced)."""
    p = HybridPlant(plant.params, plant.config)
    p.reset(plant.q, plant.v, plant.in_contact)
    p._u = np.asarray(u, dtype=float)                 # the torque and push of the period to come
    p.set_push(np.asarray(push, dtype=float), 0.0, 1.0)
    A, c, _ = p._delassus(p._current_terms())
    grounded = p.mode.grounded
    return {(m.feet, m.slide_dir): lcp.evaluate(A, c, m, grounded, (0, 0), p.friction_coefficient, lcp.Tolerances())
            for m in lcp.foot_options(grounded, (0, 0), p.mode)}


def _run(plant, efforts, *, push=None):
    """Step ``plant`` through ``efforts`` (one per period); per period: the events, and at its end the
    mode, feet (2, 2) positions and velocities, forces, and the energy balance
    W (motor work u . dq_actuated + push work F . dx_hip) - dE [J] (>= 0: what the period dissipated)."""
    data = plant.rabbit.create_data()
    out = []
    t0 = plant.t_s
    for k, u in enumerate(efforts):
        u = np.asarray(u, dtype=float)
        q0, e0 = plant.q, sum(plant.energies())
        t_end = t0 + (k + 1) * PERIOD_S
        events = plant.step(u, t_end)
        q1 = plant.q
        work = float(u @ (q1[3:] - q0[3:]))
        if push is not None and t_end <= push[1] + 1e-12:
            work += float(np.asarray(push[0]) @ (q1[:2] - q0[:2]))
        out.append(dict(events=[str(e) for e in events], mode=plant.mode, forces=plant.forces,
                        feet=plant.rabbit.foot_positions(data, q1),
                        vel=np.array([plant.rabbit.foot_velocity(data, q1, plant.v, j) for j in (0, 1)]),
                        dissipated=work - (sum(plant.energies()) - e0)))
    return out


def _check_physics(samples, mu=MU):
    for k, s in enumerate(samples):
        assert s["feet"][:, 1].min() > -1e-9, f"period {k}: a foot is below the ground: {s['feet']}"
        for leg in s["mode"].grounded:
            f_t, f_n = s["forces"][leg]
            assert f_n >= -1e-6, f"period {k}: the ground pulls foot {leg} (F_N = {f_n} N)"
            assert abs(f_t) <= mu * f_n * (1 + 1e-9) + 1e-6, f"period {k}: foot {leg} outside the cone"
            if s["mode"].feet[leg] is SLIDE:
                assert abs(f_t) == pytest.approx(mu * f_n, rel=1e-9), "sliding friction on the cone's edge"
                assert f_t * s["vel"][leg, 0] <= 1e-9, "friction opposes the slip"
        # The energy balance closes to the integrator's error; anything lost went into friction and impacts.
        assert s["dissipated"] > -1e-5, f"period {k}: the energy rose by {-s['dissipated']:.2e} J beyond the work in"


@pytest.fixture(scope="module")
def pushed_standing(standing_torques):
    """Standing in an open stance with gravity-compensating torques, pushed forward at the hip with 150 N
    for 0.15 s (the hip push of the seed's start, harder): the rear (right) foot is unloaded."""
    plant = HybridPlant(load_parameters(), PlantConfig(joint_friction=False))
    q, v, contact = standing_state(plant.rabbit, stance_width_m=0.39, knee_rad=0.3)
    plant.reset(q, v, contact)
    u, _ = standing_torques(plant.rabbit, q)
    modes = _modes_at(plant, u, push=(150.0, 0.0))
    plant.set_push(np.array([150.0, 0.0]), 0.0, 0.15)
    return plant, modes, _run(plant, [u] * 200, push=((150.0, 0.0), 0.15))


def test_pushed_double_support_has_no_consistent_set_of_sticking_and_free_feet(pushed_standing):
    """The situation the plant used to refuse: sticking pulls the rear foot, releasing it lets it fall."""
    _, modes, _ = pushed_standing
    both = modes[((STICK, STICK), (0, 0))]
    assert both.forces[1, 1] < 0.0, "sticking, the ground would pull the rear foot"
    assert not modes[((STICK, FREE), (0, 0))].consistent, "released, the rear foot accelerates down"
    assert all(not c.consistent for (feet, _), c in modes.items() if SLIDE not in feet)
    assert [key for key, c in modes.items() if c.consistent] == [((STICK, SLIDE), (0, 1))]


def test_pushed_double_support_slips_the_rear_foot_forward_with_an_event(pushed_standing):
    _, _, samples = pushed_standing
    assert samples[0]["events"][0] == "slip right"
    assert samples[0]["mode"].feet == (STICK, SLIDE) and samples[0]["mode"].slide_dir == (0, 1)
    assert samples[10]["vel"][1, 0] > 0.0, "the rear foot really slides forward"
    assert samples[10]["forces"][1, 0] < 0.0
    _check_physics(samples)
    # Sliding dissipates: over the first 10 periods (no event after the first) the energy lost is the
    # friction's work -F_T vx dt, to the trapezoid rule's accuracy.
    lost = sum(s["dissipated"] for s in samples[1:10])
    friction = sum(-0.5 * PERIOD_S * (a["forces"][1, 0] * a["vel"][1, 0] + b["forces"][1, 0] * b["vel"][1, 0])
                   for a, b in zip(samples[0:9], samples[1:10]))
    assert all(not s["events"] for s in samples[1:10])
    assert lost > 0.0 and lost == pytest.approx(friction, rel=0.02)


@pytest.fixture(scope="module")
def stiff_touchdown():
    """The end of a step of walk_1p00 under input-output linearisation with gains 900/s^2, 60/s (state and
    commands taken from that run): the right foot 0.12 mm above the ground, striking; the controller's
    answer to the impact saturates all four joints, pushing the new stance foot back."""
    plant = HybridPlant(load_parameters(), PlantConfig())
    q, v, contact = pinned_state(plant.rabbit, 0, [0.3507433, -0.1563461, 0.2595423, -0.8461006, 0.5156808],
                                 [-0.6499262, 1.2222519, 2.5910548, 0.9946097, -3.790177])
    plant.reset(q, v, contact)
    efforts = [(45.8, 62.2, 62.1, -51.6), (86.6, 77.2, 21.4, -86.0)] + [(-150.0, -150.0, 150.0, 150.0)] * 30
    first = _run(plant, efforts[:2])
    modes = _modes_at(plant, efforts[2])
    return first, modes, first + _run(plant, efforts[2:])


def test_stiff_touchdown_has_no_consistent_set_of_sticking_and_free_feet(stiff_touchdown):
    first, modes, _ = stiff_touchdown
    assert first[0]["events"] == ["impact right", "liftoff left"]
    assert first[1]["mode"].feet == (FREE, STICK)
    stance = modes[((FREE, STICK), (0, 0))]
    assert stance.forces[1, 1] < 0.0, "sticking, the ground would pull the new stance foot"
    assert not modes[((FREE, FREE), (0, 0))].consistent, "released, it accelerates down"
    assert [key for key, c in modes.items() if c.consistent] == [((FREE, SLIDE), (0, -1))]


def test_stiff_touchdown_slides_the_new_stance_foot_backward_with_an_event(stiff_touchdown):
    _, _, samples = stiff_touchdown
    assert samples[2]["events"] == ["slip right"]
    assert samples[2]["mode"].feet == (FREE, SLIDE) and samples[2]["mode"].slide_dir == (0, -1)
    assert samples[5]["vel"][1, 0] < 0.0 and samples[5]["forces"][1, 0] > 0.0
    _check_physics(samples)
    assert sum(s["dissipated"] for s in samples) > 0.0


def test_painleve_jam_is_resolved_by_a_dissipative_tangential_impact():
    """mu = 1 > 0.76 (RABBIT's single-support Painleve threshold, E_z D^-1 E_z^T / |E_z D^-1 E_x^T| at
    a straight stance leg): the stance foot sliding backward can neither slide (it would need a pulling
    normal force) nor leave (it would accelerate into the ground). An impulse stops it."""
    mu = 1.0
    plant = HybridPlant(load_parameters(), PlantConfig(joint_friction=False, friction_coefficient=mu))
    rabbit = plant.rabbit
    data = rabbit.create_data()
    q, _, contact = pinned_state(rabbit, 0, [0.2, 0.1, 0.1, -0.3, 0.8], np.zeros(5))
    v = np.linalg.lstsq(rabbit.foot_jacobian(data, q, 0), np.array([-0.2, 0.0]), rcond=None)[0]
    plant.reset(q, v, contact, sliding=(-1, 0))
    A, c, _ = plant._delassus(plant._current_terms())
    sliding = lcp.evaluate(A, c, ContactMode((SLIDE, FREE), (-1, 0)), (0,), (-1, 0), mu, lcp.Tolerances())
    free = lcp.evaluate(A, c, ContactMode((FREE, FREE)), (0,), (-1, 0), mu, lcp.Tolerances())
    assert A[1, 1] - mu * (-1) * A[1, 0] < 0.0, "negative effective normal mass while sliding backward"
    assert sliding.forces[0, 1] < 0.0 and free.motion[0, 1] < 0.0
    ke0, pe0 = plant.energies()
    events = plant.step(np.zeros(4), 1e-12)   # the resolution happens at the instant
    assert [str(e) for e in events] == ["tangential_impact left: no consistent contact set (Painleve)", "stick left"]
    ke1, pe1 = plant.energies()
    np.testing.assert_allclose(rabbit.foot_velocity(data, plant.q, plant.v, 0), 0.0, atol=1e-12)
    # The impulse is the sticking one, P = -A^-1 u-, inside the cone; it removes 1/2 u-^T A^-1 u-.
    u_minus = np.array([-0.2, 0.0])
    P = -np.linalg.solve(A[:2, :2], u_minus)
    assert P[1] > 0.0 and abs(P[0]) <= mu * P[1]
    assert ke0 - ke1 == pytest.approx(0.5 * u_minus @ np.linalg.solve(A[:2, :2], u_minus), rel=1e-6)
    assert pe1 == pytest.approx(pe0, abs=1e-9) and ke1 < ke0
    _check_physics(_run(plant, [np.zeros(4)] * 60), mu)


def test_a_foot_declared_sliding_must_move_along_its_direction():
    plant = HybridPlant(load_parameters(), PlantConfig(joint_friction=False))
    rabbit = plant.rabbit
    data = rabbit.create_data()
    q, _, contact = pinned_state(rabbit, 0, [0.2, 0.1, 0.1, -0.3, 0.8], np.zeros(5))
    v = np.linalg.lstsq(rabbit.foot_jacobian(data, q, 0), np.array([-0.2, 0.0]), rcond=None)[0]
    with pytest.raises(InitialStateError, match="left foot is declared sliding forward"):
        plant.reset(q, v, contact, sliding=(1, 0))
    with pytest.raises(InitialStateError, match="sticking foot must be at rest"):
        plant.reset(q, v, contact)
    plant.reset(q, v, contact, sliding=(-1, 0))
    assert plant.mode.feet == (SLIDE, FREE) and plant.mode.slide_dir == (-1, 0)


def test_velocity_level_solutions_all_dissipate_and_the_rule_keeps_a_consistent_reference():
    rng = np.random.default_rng(3)
    tol = lcp.Tolerances()
    for _ in range(200):
        L = rng.normal(size=(4, 4))
        A = L @ L.T + 0.05 * np.eye(4)
        u = rng.normal(size=4)
        for sol in lcp.velocity_modes(A, u, (0, 1), ContactMode((STICK, STICK)), MU, tol):
            assert lcp.dissipation_j(sol, A) >= -1e-9
            P = sol.forces.reshape(4)
            np.testing.assert_allclose(u + A @ P, sol.motion.reshape(4), atol=1e-9)
            assert P[1] >= -1e-9 and P[3] >= -1e-9
    # choose(): a consistent reference is kept; otherwise the fewest feet change.
    A = np.diag([1.0, 1.0, 1.0, 1.0])
    c = np.array([0.0, -9.81, 0.0, -9.81])   # both feet pressed down, no tangential load
    cands = [lcp.evaluate(A, c, m, (0, 1), (0, 0), MU, tol) for m in lcp.foot_options((0, 1), (0, 0), ContactMode())]
    assert lcp.choose(cands, ContactMode((STICK, STICK))).mode == ContactMode((STICK, STICK))
    assert lcp.choose(cands, ContactMode((STICK, FREE))).mode == ContactMode((STICK, STICK))
