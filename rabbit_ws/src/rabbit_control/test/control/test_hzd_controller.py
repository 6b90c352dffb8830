"""The HZD controller against the pinned 7-DOF model: on the constraint surface only the
feed-forward acts, the iol law produces exactly the commanded output acceleration, the
nominal torque keeps y'' = 0, efforts land on the right joints for both stance legs, and
the safe command, saturation and gait switching behave as documented."""
import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from rabbit_control.commutation import Phase
from rabbit_control.control import (MODE_PASSIVE, MODE_SAFE, MODE_STAND, MODE_WALK, ControllerConfig, HzdController,
                                    constraint_surface_state, hand_built_gait)
from rabbit_control.hzd.gait import load_gait, library_gait_path
from rabbit_control.hzd.outputs import VirtualLegGeometry, h0_indices
from rabbit_control.hzd.surface import surface_points
from rabbit_control.hzd.zero_dynamics import ZeroDynamics
from rabbit_description.dynamics import constrained_dynamics
from rabbit_description.errors import ParameterError
from rabbit_description.model import ACTUATED, B, HIP, IPITCH, KNEE, RabbitModel

RABBIT = RabbitModel()
GAIT = hand_built_gait(RABBIT.params)
GEO = VirtualLegGeometry(RABBIT.params.femur.length_m, RABBIT.params.tibia.length_m)
WALK = {0: Phase.SINGLE_LEFT, 1: Phase.SINGLE_RIGHT}
NO_LIMIT = dict(torque_limit_nm=1e4)


def controller(**kw):
    return HzdController(RABBIT, kw.pop("gait", GAIT), ControllerConfig(**kw))


def state(q, v, cycle=0, valid=True):
    return SimpleNamespace(q=np.asarray(q, float), v=np.asarray(v, float), cycle=cycle, valid=valid)


def phase(ph, step=0):
    return SimpleNamespace(phase=int(ph), step=step)


def on_surface(theta, theta_dot, st, gait=GAIT, offset=0.0):
    """(q, v) on Z from the gait designer's surface (rabbit_control.hzd.surface), not the controller's code."""
    alpha = gait.alpha.copy()
    alpha[[0, 2]] -= offset
    p = surface_points(GEO, alpha, gait.theta_plus, gait.theta_minus, np.array([theta]), stance=st)
    return p.q[0].copy(), p.dq[0] * theta_dot


def pinned(q, v, st):
    """v with the base rates that keep foot ``st`` still."""
    J = RABBIT.foot_jacobian(RABBIT.create_data(), q, st)
    v = v.copy()
    v[:2] = -np.linalg.solve(J[:, :2], J[:, 2:] @ v[2:])
    return v


def output_rate(q, v, st, gait=GAIT):
    """y' = h0' - hd'(theta) theta_dot, from the gait and the model's theta (independent of the controller)."""
    data = RABBIT.create_data()
    theta, theta_dot = RABBIT.virtual_leg_angle_rate(data, q, v, st)
    _, dhd, _ = gait.desired(theta)
    return v[list(h0_indices(st))] - dhd * theta_dot


def output_acceleration(q, v, qdd, st, gait=GAIT, h=1e-6):
    """y'' by a central difference of y' along the motion (q, v, qdd)."""
    fwd = output_rate(q + h * v + 0.5 * h * h * qdd, v + h * qdd, st, gait)
    bwd = output_rate(q - h * v + 0.5 * h * h * qdd, v - h * qdd, st, gait)
    return (fwd - bwd) / (2 * h)


def urdf_from_stance_order(u_h0, st):
    u = np.zeros(4)
    u[[ACTUATED.index(i) for i in h0_indices(st)]] = u_h0
    return u


@pytest.mark.parametrize("st", [0, 1])
def test_on_the_constraint_surface_the_pd_law_gives_the_feed_forward_only(st):
    q, v = on_surface(0.05, 1.1, st)
    c = controller(**NO_LIMIT)
    out = c.step(0.0, 0, state(q, v), phase(WALK[st]))
    assert out.mode == MODE_WALK and out.stance_leg == st
    np.testing.assert_allclose(out.y, 0.0, atol=1e-12)
    np.testing.assert_allclose(out.dy, 0.0, atol=1e-12)
    np.testing.assert_allclose(out.effort, c.friction.torque(v[3:]), atol=1e-9)        # friction feed-forward only
    cf = controller(pd_feedforward=True, **NO_LIMIT)
    out_ff = cf.step(0.0, 0, state(q, v), phase(WALK[st]))
    np.testing.assert_allclose(out_ff.effort, cf.friction.torque(v[3:]) + cf.nominal_torque(q, st, 0.05, 1.1), atol=1e-9)


@pytest.mark.parametrize("st", [0, 1])
def test_the_nominal_torque_is_the_gait_designers_u_star_and_keeps_the_outputs_on_the_surface(st):
    zd = ZeroDynamics(RABBIT, GAIT.alpha, GAIT.theta_plus, GAIT.theta_minus)
    data = RABBIT.create_data()
    c = controller(pd_feedforward=True, friction_scale=0.0, **NO_LIMIT)
    for theta, theta_dot in ((-0.15, 0.9), (0.0, 1.3), (0.17, 0.6)):
        u = c.nominal_torque(np.zeros(7), st, theta, theta_dot)
        u_zd = zd.terms(np.array([theta])).constraint_torque(np.array([theta_dot]))[0]   # seed eq. (13), stance order
        np.testing.assert_allclose(u, urdf_from_stance_order(u_zd, st), rtol=1e-8, atol=1e-8)
        q, v = on_surface(theta, theta_dot, st)
        qdd, F = constrained_dynamics(RABBIT, data, q, v, B @ u, [st])
        np.testing.assert_allclose(output_acceleration(q, v, qdd, st), 0.0, atol=1e-5)
        assert F[0, 1] > 0     # the stance foot is pushed on, not pulled


@pytest.mark.parametrize("st", [0, 1])
def test_the_iol_law_produces_exactly_the_commanded_output_acceleration(st):
    rng = np.random.default_rng(20 + st)
    data = RABBIT.create_data()
    cfg = dict(law="iol", friction_scale=0.0, iol_kp_1_s2=900.0, iol_kd_1_s=60.0, iol_epsilon=0.8, **NO_LIMIT)
    for _ in range(6):
        theta, theta_dot = rng.uniform(-0.15, 0.15), rng.uniform(0.5, 1.5)
        q, v = on_surface(theta, theta_dot, st)
        q[3:] += rng.normal(0.0, 0.04, 4)
        v[2:] += rng.normal(0.0, 0.3, 5)
        v = pinned(q, v, st)
        out = controller(**cfg).step(0.0, 0, state(q, v), phase(WALK[st]))
        np.testing.assert_allclose(out.dy, output_rate(q, v, st), atol=1e-10)
        qdd, _ = constrained_dynamics(RABBIT, data, q, v, B @ out.effort, [st])
        commanded = -(900.0 / 0.8**2) * out.y - (60.0 / 0.8) * out.dy
        np.testing.assert_allclose(output_acceleration(q, v, qdd, st), commanded, rtol=1e-6, atol=1e-4)


def test_iol_uses_only_the_measured_angles_and_rates_not_the_base_rates_given():
    q, v = on_surface(0.02, 1.0, 0)
    q[3:] += 0.03
    v_wrong = v.copy()
    v_wrong[:2] += (0.4, -0.2)         # an estimate labelled with the other stance leg
    a = controller(law="iol").step(0.0, 0, state(q, pinned(q, v, 0)), phase(Phase.SINGLE_LEFT))
    b = controller(law="iol").step(0.0, 0, state(q, v_wrong), phase(Phase.SINGLE_LEFT))
    np.testing.assert_allclose(a.effort, b.effort, atol=1e-9)


@pytest.mark.parametrize("st", [0, 1])
def test_efforts_map_from_stance_swing_order_to_the_urdf_joints(st):
    c = controller(friction_scale=0.0)
    kp_hip, kp_knee = c.config.pd_kp_hip_nm_rad, c.config.pd_kp_knee_nm_rad
    q0, _ = on_surface(0.0, 0.0, st)
    zero = np.zeros(7)
    sw = 1 - st
    # stance hip +d with the pitch -d keeps theta: only the stance-hip output moves
    cases = [({HIP[st]: 0.01, IPITCH: -0.01}, HIP[st], -kp_hip * 0.01),
             ({HIP[sw]: 0.01}, HIP[sw], -kp_hip * 0.01),
             ({KNEE[sw]: -0.02}, KNEE[sw], kp_knee * 0.02)]
    for change, joint, expected in cases:
        q = q0.copy()
        for i, d in change.items():
            q[i] += d
        out = c.step(0.0, 0, state(q, zero), phase(WALK[st]))
        want = np.zeros(4)
        want[ACTUATED.index(joint)] = expected
        np.testing.assert_allclose(out.effort, want, atol=1e-9)


def test_saturation_clips_at_the_limit_and_flags_the_joints():
    q, v = on_surface(0.0, 1.0, 1)
    q[HIP[0]] += 0.2                                   # left = swing hip: 2000 x 0.2 = 400 N m wanted
    out = controller(torque_limit_nm=150.0, friction_scale=0.0).step(0.0, 0, state(q, v), phase(Phase.SINGLE_RIGHT))
    assert out.effort[0] == pytest.approx(-150.0)
    assert out.saturated and out.saturated_joints == (True, False, False, False)
    assert np.all(np.abs(out.effort) <= 150.0)


def test_a_stale_estimate_gets_the_safe_damping_command():
    q, v = on_surface(0.0, 1.0, 0)
    c = controller(max_state_age_cycles=2, safe_damping_nms_rad=20.0)
    assert c.step(0.0, 12, state(q, v, cycle=10), phase(Phase.SINGLE_LEFT)).mode == MODE_WALK
    out = c.step(0.0, 13, state(q, v, cycle=10), phase(Phase.SINGLE_LEFT))
    assert out.mode == MODE_SAFE and "stale" in out.safe_reason
    np.testing.assert_allclose(out.effort, -20.0 * v[3:])
    assert out.safe_cycles == 1 and out.errors == 0


@pytest.mark.parametrize("bad", ["q", "v"])
def test_nan_anywhere_gives_the_safe_command_a_counted_error_and_no_nan_out(bad):
    q, v = on_surface(0.0, 1.0, 0)
    (q if bad == "q" else v)[4] = np.nan
    c = controller()
    out = c.step(0.0, 0, state(q, v), phase(Phase.SINGLE_LEFT))
    assert out.mode == MODE_SAFE and out.errors == 1 and "non-finite" in out.safe_reason
    for field in ("effort", "y", "dy", "h_desired", "h_actual"):
        assert np.all(np.isfinite(getattr(out, field)))
    assert math.isfinite(out.theta) and math.isfinite(out.s)


@pytest.mark.parametrize("ph, valid, words", [(Phase.FALLEN, True, "FALLEN"), (Phase.STOPPED, True, "STOPPED"),
                                              (Phase.SINGLE_LEFT, False, "state invalid"), (9, True, "unknown phase")])
def test_fallen_stopped_invalid_or_unknown_phase_give_the_safe_command(ph, valid, words):
    q, v = on_surface(0.0, 1.0, 0)
    out = controller().step(0.0, 0, state(q, v, valid=valid), phase(ph))
    assert out.mode == MODE_SAFE and words in out.safe_reason


def test_a_gait_switch_takes_effect_only_at_the_next_impact():
    other = replace(GAIT, name="other", alpha=GAIT.alpha + 0.05)
    c = controller(switch_blend_s=0.0)
    q, v = on_surface(-0.1, 1.0, 0)
    c.step(0.0, 0, state(q, v), phase(Phase.SINGLE_LEFT, step=3))
    ok, msg = c.request_gait(other)
    assert ok and "next impact" in msg
    out = c.step(0.0015, 1, state(q, v, 1), phase(Phase.SINGLE_LEFT, step=3))
    assert out.gait == GAIT.name
    np.testing.assert_allclose(out.h_desired, GAIT.desired(out.theta)[0])
    q, v = on_surface(GAIT.theta_plus + 0.01, 1.0, 1)
    out = c.step(0.003, 2, state(q, v, 2), phase(Phase.SINGLE_RIGHT, step=4))      # the impact
    assert out.gait == "other"
    np.testing.assert_allclose(out.h_desired, other.desired(out.theta)[0])
    # the jump in y at the switch is the difference of the two gaits (no blending)
    np.testing.assert_allclose(out.y, -0.05, atol=1e-12)


def test_a_gait_switch_blends_the_impact_error_out_by_mid_step():
    """With switch_blend_s the output is zero at the switch and the new gait's own from s0 + blend on."""
    other = replace(GAIT, name="other", alpha=GAIT.alpha + 0.05)
    c = controller(switch_blend_s=0.5)
    q, v = on_surface(0.2, 1.0, 0)
    c.step(0.0, 0, state(q, v), phase(Phase.SINGLE_LEFT, step=3))
    c.request_gait(other)
    th0 = GAIT.theta_plus + 0.01
    q, v = on_surface(th0, 1.0, 1)                       # on the OLD gait's surface, just after the impact
    out = c.step(0.0015, 1, state(q, v, 1), phase(Phase.SINGLE_RIGHT, step=4))
    assert out.gait == "other"
    np.testing.assert_allclose(out.y, 0.0, atol=1e-12)   # no jump
    s0 = out.s
    span = other.theta_minus - other.theta_plus
    # a quarter of the way: between the two gaits; past s0 + 0.5: the new gait exactly
    th = other.theta_plus + (s0 + 0.25) * span
    mid = c.step(0.003, 2, state(*on_surface(th, 1.0, 1), 2), phase(Phase.SINGLE_RIGHT, step=4))
    d = mid.h_desired - other.desired(th)[0]
    assert np.all(d < -1e-3) and np.all(d > -0.05)
    th = other.theta_plus + (s0 + 0.55) * span
    late = c.step(0.0045, 3, state(*on_surface(th, 1.0, 1), 3), phase(Phase.SINGLE_RIGHT, step=4))
    np.testing.assert_allclose(late.h_desired, other.desired(th)[0], atol=1e-12)


@pytest.mark.parametrize("front", [0, 1])
def test_standing_holds_the_open_stance_in_static_equilibrium(front):
    q, v = on_surface(GAIT.theta_plus, 0.0, front)        # both feet on the ground, front foot pinned
    data = RABBIT.create_data()
    assert abs(RABBIT.foot_position(data, q, 1 - front)[1]) < 1e-9
    out = controller().step(0.0, 0, state(q, v), phase(Phase.STANDING))
    assert out.mode == MODE_STAND and out.stance_leg == front
    np.testing.assert_allclose(out.y, 0.0, atol=1e-12)
    qdd, F = constrained_dynamics(RABBIT, data, q, v, B @ out.effort, [0, 1])
    np.testing.assert_allclose(qdd, 0.0, atol=1e-9)       # gravity is held by the torques and the ground
    assert np.all(F[:, 1] > 0)
    no_gc = controller(stand_gravity_compensation=False).step(0.0, 0, state(q, v), phase(Phase.STANDING))
    np.testing.assert_allclose(no_gc.effort, 0.0, atol=1e-9)   # at the target the PD part is zero


def test_the_torso_offset_is_slewed_and_leans_the_torso_on_the_surface():
    c = controller(torso_offset_rate_rad_s=0.5, friction_scale=0.0)
    c.set_torso_offset(0.1)
    q, v = on_surface(0.0, 1.0, 0, offset=0.1)
    out = c.step(0.0, 0, state(q, v), phase(Phase.SINGLE_LEFT))
    assert out.torso_offset == 0.0
    out = c.step(0.0015, 1, state(q, v, 1), phase(Phase.SINGLE_LEFT))
    assert out.torso_offset == pytest.approx(0.5 * 0.0015)
    for k in range(2, 200):
        out = c.step(k * 0.0015, k, state(q, v, k), phase(Phase.SINGLE_LEFT))
    assert out.torso_offset == pytest.approx(0.1)
    np.testing.assert_allclose(out.y, 0.0, atol=1e-12)     # the leaned surface is the new target
    np.testing.assert_allclose(out.effort, 0.0, atol=1e-9)
    q0, _ = on_surface(0.0, 1.0, 0)
    assert q[IPITCH] - q0[IPITCH] == pytest.approx(0.1)    # the torso leans forward by the offset
    with pytest.raises(Exception, match="torso_offset_max_rad"):
        c.set_torso_offset(1.0)


def test_passive_mode_gives_zero_torque_but_safety_still_applies():
    q, v = on_surface(0.0, 1.0, 0)
    c = controller(passive=True)
    out = c.step(0.0, 0, state(q, v), phase(Phase.SINGLE_LEFT))
    assert out.mode == MODE_PASSIVE and np.all(out.effort == 0.0)
    assert c.step(0.0, 1, state(q, v, 1), phase(Phase.FALLEN)).mode == MODE_SAFE


def test_the_controllers_surface_state_is_the_gait_designers():
    for st in (0, 1):
        for theta in (-0.18, 0.0, 0.12):
            q, v = constraint_surface_state(GEO, GAIT, st, theta, 0.8, torso_offset_rad=0.05)
            qz, vz = on_surface(theta, 0.8, st, offset=0.05)
            np.testing.assert_allclose(q, qz, atol=1e-12)
            np.testing.assert_allclose(v, vz, atol=1e-12)


def test_the_shipped_gait_is_usable_with_both_laws():
    gait = load_gait(library_gait_path("walk_0p75"), expected_fingerprint=RABBIT.params.fingerprint())
    for law in ("pd", "iol"):
        c = controller(gait=gait, law=law, pd_feedforward=True)
        q, v = on_surface(0.0, 1.2, 1, gait=gait)
        out = c.step(0.0, 0, state(q, v), phase(Phase.SINGLE_RIGHT))
        assert out.mode == MODE_WALK and not out.saturated
        np.testing.assert_allclose(out.y, 0.0, atol=1e-12)


def test_bad_configuration_names_the_parameter():
    with pytest.raises(ParameterError, match="ControllerConfig.law"):
        ControllerConfig(law="lqr")
    with pytest.raises(ParameterError, match="ControllerConfig.torque_limit_nm"):
        ControllerConfig(torque_limit_nm=-1.0)
    with pytest.raises(ParameterError, match=r"ControllerConfig.standing_posture_rad"):
        ControllerConfig(standing_posture_rad=(0.1, 0.2))
