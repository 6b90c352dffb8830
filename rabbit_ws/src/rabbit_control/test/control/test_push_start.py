"""The seed's push start with the defaults of `rabbit walk` (the cores in one loop, graph.offline):
standing in the open stance, walking enabled, a hip push; RABBIT must go over its first step and
walk forward at once, the hip moving at about 0.4 m/s when the push ends. Convergence over 20
steps is the graph test's (tests/test_walk.py)."""
import pytest

from rabbit_control.graph.bringup import WalkOptions
from rabbit_control.graph.offline import OfflineRun
from rabbit_control.graph.scenario import Scenario
from rabbit_control.hzd.gait import library_gait_path, load_gait
from rabbit_description.parameters import load_parameters

PARAMS = load_parameters()
GAIT = load_gait(library_gait_path("walk_0p75"), expected_fingerprint=PARAMS.fingerprint())


def _push_start(steps: int, **push):
    run = OfflineRun(GAIT, PARAMS, scenario=Scenario(start="rest", **push))
    period = run.sim.config.period_s
    end = int(round(run.scenario.push_at_s / period)) + int(round(run.scenario.push_duration_s / period))
    seen = {}

    def on_cycle(k, est, ph, out):
        if k == end:
            seen["hip_vx"] = float(run.sim.truth().v[0])
    summary = run.run(steps=steps, max_time_s=steps * 0.7 + 2.0, on_cycle=on_cycle)
    return run, summary, seen["hip_vx"]


def test_offline_run_and_rabbit_walk_share_the_push_start():
    """One scenario type, one set of defaults: the push start of both is the seed's (rest, a hip push)."""
    walk = WalkOptions()
    offline = OfflineRun(GAIT, PARAMS)
    assert walk.scenario == offline.scenario == Scenario()
    assert offline.scenario.start == "rest"
    assert offline.scenario.push == (0.3, (115.0, 0.0), 0.25)
    assert Scenario(start="orbit").push is None and Scenario(start="orbit").walk_time_s == 0.0


def test_default_push_start_walks_forward_from_the_first_step():
    run, s, hip_vx = _push_start(4)
    assert hip_vx == pytest.approx(0.45, abs=0.08), "about 0.4 m/s at the end of the push"
    assert not s["fell"] and s["steps"] == 4
    assert run.commutation.backward_steps == 0
    assert all(td > 0.5 for td in s["theta_dot_minus"]), s["theta_dot_minus"]   # forward steps
    assert s["step_lengths_m"][0] > 0.3


def test_a_push_below_the_threshold_rocks_back_first():
    """100 N for 0.25 s leaves the hip at about 0.34 m/s: the robot stops short of the top of its
    zero-dynamics potential and steps backward before it walks (what the default avoids)."""
    run, s, hip_vx = _push_start(1, push_force_n=100.0, push_duration_s=0.25)
    assert hip_vx < 0.38
    assert not s["fell"] and run.commutation.backward_steps == 1
