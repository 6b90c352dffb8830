"""The four cores chained on the simulator core (no ROS): raw counts -> driver -> estimator ->
commutation -> controller -> torques, on the shipped 0.75 m/s gait. Seed behaviours: steady
walking at the designed rate with the virtual constraints held, and backward steps when
pushed back, after which forward walking resumes."""
import math

import numpy as np
import pytest

from rabbit_control.commutation import LEG_NONE, LegCommutation, Phase
from rabbit_control.control import MODE_WALK, ControllerConfig, HzdController, constraint_surface_state
from rabbit_control.driver import EncoderDriver
from rabbit_control.estimation import Estimator
from rabbit_control.hzd.gait import load_gait, library_gait_path
from rabbit_control.hzd.zero_dynamics import ZeroDynamics
from rabbit_description.model import RabbitModel
from rabbit_sim_bridge.simulator import SimConfig, Simulator

RABBIT = RabbitModel()
GAIT = load_gait(library_gait_path("walk_0p75"), expected_fingerprint=RABBIT.params.fingerprint())


def walk(law: str, steps: int, push=None):
    """Run until ``steps`` touchdowns or a fall; returns the per-cycle log."""
    sim = Simulator(SimConfig())
    ctl = HzdController(RABBIT, GAIT, ControllerConfig(law=law))
    # start on the constraint surface just after an impact, with the orbit's post-impact momentum
    theta0 = GAIT.theta_plus + 0.03 * (GAIT.theta_minus - GAIT.theta_plus)
    inertia = ZeroDynamics(RABBIT, GAIT.alpha, GAIT.theta_plus, GAIT.theta_minus).terms(np.array([theta0])).inertia[0]
    sigma_plus = math.sqrt(GAIT.figures["delta_zero_sq"]) * GAIT.figures["sigma_minus"]
    q, v = constraint_surface_state(ctl.geometry, GAIT, 1, theta0, sigma_plus / inertia)
    sim.reset(sim.pinned_state(1, q[2:], v[2:]))
    drv, est, com = EncoderDriver(RABBIT.params), Estimator(RABBIT), LegCommutation(RABBIT.params, GAIT)
    com.request_walk()
    stance, log = LEG_NONE, []
    for _ in range(int(steps * 0.7 / sim.config.period_s)):
        r = sim.read_sensors()
        if push is not None and r.cycle == round(push[0] / sim.config.period_s):
            sim.push((push[1], 0.0), push[2])
        m = drv.step(r.time_s, r.cycle, joint_counts=r.joint_counts, motor_counts=r.motor_counts,
                     torso_counts=r.torso_counts, boom_surge_counts=r.boom_surge_counts,
                     boom_pitch_counts=r.boom_pitch_counts, contact=r.contact)
        e = est.step(r.time_s, r.cycle, m.position, m.velocity, stance)
        p = com.step(r.time_s, r.cycle, e, m.contact)
        stance = p.stance_leg
        c = ctl.step(r.time_s, r.cycle, e, p)
        assert sim.apply_command(r.cycle, c.effort).accepted
        sim.step()
        log.append((r.time_s, sim.truth().q[0], p, c))
        if p.phase in (Phase.FALLEN, Phase.STOPPED) or p.step >= steps:
            break
    return log


@pytest.mark.parametrize("law", ["pd", "iol"])
def test_the_chained_cores_walk_the_shipped_gait_at_its_design_rate(law):
    log = walk(law, 6)
    phases = [p for _, _, p, _ in log]
    assert phases[-1].phase in (Phase.SINGLE_LEFT, Phase.SINGLE_RIGHT) and phases[-1].step == 6
    impacts = [(t, x) for t, x, p, _ in log if p.transition and p.previous_phase != Phase.STANDING]
    (t1, x1), (tn, xn) = impacts[1], impacts[-1]
    period = (tn - t1) / (len(impacts) - 2)
    assert period == pytest.approx(GAIT.figures["step_period_s"], rel=0.1)
    assert (xn - x1) / (tn - t1) == pytest.approx(GAIT.figures["speed_mps"], rel=0.1)
    after_first_step = [c for t, _, _, c in log if t > impacts[0][0] + 0.05]
    assert all(c.mode == MODE_WALK for c in after_first_step)
    # mid-step (away from the impacts and their debounce) no torque reaches the limit
    mid_step = [c for t, _, _, c in log if t > impacts[0][0] + 0.05 and all(abs(t - ti) > 0.03 for ti, _ in impacts)]
    assert mid_step and not any(c.saturated for c in mid_step)
    assert max(float(np.max(np.abs(c.y))) for c in after_first_step) < 0.05     # constraints held within 3 deg
    assert all("forward" in p.reason for p in phases if p.transition and p.previous_phase != Phase.STANDING)


def test_pushed_back_the_robot_steps_backward_then_walks_on():
    log = walk("pd", 8, push=(2.1, -300.0, 0.15))
    last = log[-1][2]
    assert last.phase != Phase.FALLEN and last.step == 8
    reasons = [p.reason for _, _, p, _ in log if p.transition]
    backward = [i for i, r in enumerate(reasons) if "backward" in r]
    assert backward and last.backward_steps >= 1
    assert any("forward" in r for r in reasons[backward[-1] + 1:])      # forward walking resumed
