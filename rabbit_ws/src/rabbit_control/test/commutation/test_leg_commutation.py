"""Leg commutation: walk start on the front leg, guarded touchdowns (bounces and scuffs do
not swap the legs), backward steps, falls, stop, invalid states and gait switches."""
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from rabbit_control.commutation import CommutationConfig, LegCommutation, Phase
from rabbit_control.control import hand_built_gait
from rabbit_control.errors import GaitError
from rabbit_control.hzd.outputs import VirtualLegGeometry
from rabbit_control.hzd.surface import surface_points
from rabbit_description.errors import ParameterError
from rabbit_description.model import HIP, IPITCH, IZ
from rabbit_description.parameters import load_parameters

P = load_parameters()
GAIT = hand_built_gait(P)
GEO = VirtualLegGeometry(P.femur.length_m, P.tibia.length_m)
DT = P.sample_period_s


def on_gait(s, stance, theta_dot=1.0, gait=GAIT, valid=True):
    """An estimate on the gait's constraint surface at phase s, stance foot at the origin."""
    theta = gait.theta_plus + s * (gait.theta_minus - gait.theta_plus)
    pts = surface_points(GEO, gait.alpha, gait.theta_plus, gait.theta_minus, np.array([theta]), stance=stance)
    return SimpleNamespace(q=pts.q[0], v=pts.dq[0] * theta_dot, valid=valid, sigma=12.5 * theta_dot)


class Run:
    """Drives a LegCommutation sample by sample."""

    def __init__(self, config=None, gait=GAIT):
        self.lc = LegCommutation(P, gait, config)
        self.k = 0

    def step(self, state, contact):
        out = self.lc.step(self.k * DT, self.k, state, contact)
        self.k += 1
        return out

    def hold(self, seconds, state, contact):
        out = None
        for _ in range(int(round(seconds / DT))):
            out = self.step(state, contact)
        return out

    def walking_on(self, stance):
        """Standing in the gait's open stance with ``stance`` the front leg, then walking."""
        self.step(on_gait(0.0, stance, 0.0), (True, True))
        assert self.lc.request_walk()[0]
        out = self.step(on_gait(0.0, stance, 0.0), (True, True))
        assert out.phase == (Phase.SINGLE_LEFT if stance == 0 else Phase.SINGLE_RIGHT)
        return out


def swing_contact(stance, closed):
    return (True, closed) if stance == 0 else (closed, True)


@pytest.mark.parametrize("front", [0, 1])
def test_walking_starts_on_the_front_leg(front):
    r = Run()
    out = r.step(on_gait(0.0, front, 0.0), (True, True))
    assert out.phase == Phase.STANDING and not out.transition
    r.lc.request_walk()
    out = r.step(on_gait(0.0, front, 0.0), (True, True))
    assert out.transition and out.previous_phase == Phase.STANDING
    assert out.stance_leg == front and out.step == 0
    assert ("left" if front == 0 else "right") in out.reason and "front leg" in out.reason


def test_touchdown_near_theta_minus_swaps_the_legs_and_counts_a_step():
    r = Run()
    r.walking_on(0)
    r.hold(0.3, on_gait(0.5, 0), swing_contact(0, False))          # swing foot in the air
    pre = on_gait(0.97, 0)
    out = r.step(pre, swing_contact(0, True))
    assert out.transition and out.phase == Phase.SINGLE_RIGHT and out.previous_phase == Phase.SINGLE_LEFT
    assert out.step == 1 and out.backward_steps == 0
    assert out.theta_at_transition == pytest.approx(GEO.theta(pre.q, 0), abs=1e-12)
    assert out.sigma_at_transition == pytest.approx(pre.sigma)
    assert "touchdown right (forward)" in out.reason
    # and back: the next step ends on the left leg
    r.hold(0.3, on_gait(0.5, 1), swing_contact(1, False))
    out = r.step(on_gait(0.9, 1), swing_contact(1, True))
    assert out.phase == Phase.SINGLE_LEFT and out.step == 2


def test_a_bounce_or_scuff_early_in_the_step_does_not_swap_the_legs():
    r = Run()
    r.walking_on(0)
    r.hold(0.2, on_gait(0.3, 0), swing_contact(0, False))
    out = r.hold(0.01, on_gait(0.35, 0), swing_contact(0, True))   # scuff at s = 0.35 after 0.2 s
    assert out.phase == Phase.SINGLE_LEFT and out.step == 0 and out.rejected_touchdowns == 1
    out = r.step(on_gait(0.4, 0), swing_contact(0, False))
    assert out.phase == Phase.SINGLE_LEFT


def test_no_touchdown_is_accepted_before_the_minimum_time_in_phase():
    r = Run(CommutationConfig(min_time_in_phase_s=0.15))
    r.walking_on(0)
    r.hold(0.05, on_gait(0.5, 0), swing_contact(0, False))
    out = r.step(on_gait(0.95, 0), swing_contact(0, True))         # a theta glitch at 0.05 s
    assert out.phase == Phase.SINGLE_LEFT
    r.hold(0.15, on_gait(0.6, 0), swing_contact(0, False))
    assert r.step(on_gait(0.95, 0), swing_contact(0, True)).phase == Phase.SINGLE_RIGHT


def test_a_swing_foot_that_never_lifted_cannot_touch_down():
    r = Run()
    r.walking_on(0)
    out = r.hold(0.4, on_gait(0.95, 0), (True, True))              # rear foot never left the ground
    assert out.phase == Phase.SINGLE_LEFT and out.step == 0


def test_walking_backward_swaps_the_legs_near_theta_plus():
    r = Run()
    r.walking_on(1)
    r.hold(0.2, on_gait(0.6, 1, 0.8), swing_contact(1, False))
    r.hold(0.1, on_gait(0.3, 1, -0.5), swing_contact(1, False))     # pushed back: theta decreasing
    out = r.step(on_gait(0.05, 1, -0.5), swing_contact(1, True))
    assert out.transition and out.phase == Phase.SINGLE_LEFT
    assert out.step == 1 and out.backward_steps == 1 and "backward" in out.reason
    # the new stance leg starts near s = 1 moving back; its old-stance foot is still down: not armed
    out = r.hold(0.3, on_gait(0.9, 0, -0.5), (True, True))
    assert out.phase == Phase.SINGLE_LEFT and out.step == 1


def test_a_scuff_just_after_lift_off_moving_forward_is_not_a_backward_step():
    r = Run(CommutationConfig(min_time_in_phase_s=0.0))
    r.walking_on(0)
    r.hold(0.02, on_gait(0.05, 0, 1.2), swing_contact(0, False))
    out = r.step(on_gait(0.08, 0, 1.2), swing_contact(0, True))
    assert out.phase == Phase.SINGLE_LEFT and out.rejected_touchdowns == 1


def test_a_touch_at_the_end_of_a_step_while_moving_backward_is_not_a_forward_step():
    r = Run()
    r.walking_on(0)
    r.hold(0.3, on_gait(0.9, 0, -0.5), swing_contact(0, False))
    assert r.step(on_gait(0.9, 0, -0.5), swing_contact(0, True)).phase == Phase.SINGLE_LEFT


def _with(state, **q_changes):
    q = state.q.copy()
    for i, x in q_changes.items():
        q[int(i)] = x
    return SimpleNamespace(q=q, v=state.v, valid=True, sigma=0.0)


@pytest.mark.parametrize("change, words", [
    ({IZ: 0.45}, "hip at 0.450 m"),
    ({IPITCH: 0.8}, "torso pitched"),
    ({IZ: 0.55, IPITCH: 0.0, HIP[0]: -1.0, HIP[1]: 0.0}, "right knee at 0.150 m"),
])
def test_a_fall_is_detected_from_hip_height_torso_pitch_or_a_knee(change, words):
    r = Run()
    r.walking_on(0)
    out = r.step(_with(on_gait(0.5, 0), **{str(k): v for k, v in change.items()}), swing_contact(0, False))
    assert out.phase == Phase.FALLEN and out.transition and words in out.reason
    assert r.hold(0.5, on_gait(0.5, 0), (True, True)).phase == Phase.FALLEN      # terminal
    assert not r.lc.request_walk()[0]


def test_the_stance_switch_open_too_long_is_an_unexpected_lift_off():
    r = Run(CommutationConfig(liftoff_timeout_s=0.03))
    r.walking_on(0)
    out = r.hold(0.02, on_gait(0.4, 0), (False, False))              # a short flicker: fine
    assert out.phase == Phase.SINGLE_LEFT
    r.step(on_gait(0.4, 0), (True, False))
    out = r.hold(0.04, on_gait(0.45, 0), (False, False))
    assert out.phase == Phase.FALLEN and "unexpected lift-off" in out.reason and "left" in out.reason


def test_stop_is_commanded_from_any_phase_and_lasts_until_reset():
    r = Run()
    r.walking_on(0)
    assert r.lc.request_stop()[0]
    out = r.step(on_gait(0.5, 0), swing_contact(0, False))
    assert out.phase == Phase.STOPPED and out.reason == "stop commanded"
    assert r.hold(0.3, on_gait(0.97, 0), swing_contact(0, True)).phase == Phase.STOPPED
    r.lc.reset()
    assert r.step(on_gait(0.0, 0, 0.0), (True, True)).phase == Phase.STANDING


def test_an_invalid_state_takes_no_decision():
    r = Run()
    r.walking_on(0)
    r.hold(0.3, on_gait(0.5, 0), swing_contact(0, False))
    bad = on_gait(0.97, 0, valid=False)
    out = r.hold(0.02, bad, swing_contact(0, True))
    assert out.phase == Phase.SINGLE_LEFT and out.invalid_states == round(0.02 / DT)
    fallen_but_invalid = SimpleNamespace(q=_with(on_gait(0.5, 0), **{str(IZ): 0.1}).q, v=bad.v, valid=False)
    assert r.step(fallen_but_invalid, swing_contact(0, True)).phase == Phase.SINGLE_LEFT
    assert r.step(on_gait(0.97, 0), swing_contact(0, True)).phase == Phase.SINGLE_RIGHT


def test_a_gait_switch_takes_effect_at_the_next_touchdown():
    wide = replace(GAIT, name="wide", theta_plus=-0.3, theta_minus=0.3)
    r = Run()
    r.walking_on(0)
    ok, msg = r.lc.request_gait(wide)
    assert ok and "next touchdown" in msg
    r.hold(0.3, on_gait(0.5, 0), swing_contact(0, False))
    out = r.step(on_gait(0.85, 0), swing_contact(0, True))          # s 0.85 of the old gait: accepted
    assert out.phase == Phase.SINGLE_RIGHT and out.gait == "wide"
    r.hold(0.3, on_gait(0.5, 1), swing_contact(1, False))
    # theta 0.7 x 0.2 = 0.14 rad is s 0.73 of the wide gait: below the guard now
    assert r.step(on_gait(0.85, 1), swing_contact(1, True)).phase == Phase.SINGLE_RIGHT


def test_a_backward_gait_range_and_bad_configuration_are_refused():
    with pytest.raises(GaitError, match="theta_minus"):
        LegCommutation(P, replace(GAIT, theta_plus=0.2, theta_minus=-0.2))
    with pytest.raises(ParameterError, match="CommutationConfig.guard_s_forward"):
        CommutationConfig(guard_s_forward=1.5)
