"""The seed's push start with the defaults of `rabbit walk` (the cores in one loop, graph.offline):
standing in the open stance, walking enabled, a hip push; RABBIT must go over its first step and
walk forward at once, the hip moving at about 0.4 m/s when the push ends. Convergence over 20
steps is the graph test's (tests/test_walk.py)."""
import dataclasses

import pytest

from rabbit_control.graph.bringup import WalkOptions
from rabbit_control.graph.offline import OfflineRun
from rabbit_control.hzd.gait import library_gait_path, load_gait
from rabbit_description.parameters import load_parameters

PARAMS = load_parameters()
GAIT = load_gait(library_gait_path("walk_0p75"), expected_fingerprint=PARAMS.fingerprint())


def _push_start(steps: int, **push):
    run = OfflineRun(GAIT, PARAMS, start="rest", **push)
    period = run.sim.config.period_s
    end = int(round(run.push_at_s / period)) + int(round(run.push_duration_s / period))
    seen = {}

    def on_cycle(k, est, ph, out):
        if k == end:
            seen["hip_vx"] = float(run.sim.truth().v[0])
    summary = run.run(steps=steps, max_time_s=steps * 0.7 + 2.0, on_cycle=on_cycle)
    return run, summary, seen["hip_vx"]


def test_offline_run_and_rabbit_walk_share_the_push_start():
    walk, offline = WalkOptions(), {f.name: f.default for f in dataclasses.fields(OfflineRun)}
    assert offline["start"] == walk.start == "rest"
    assert (offline["walk_at_s"], offline["push_at_s"], offline["push_duration_s"]) == \
        (walk.walk_at_s, walk.push_at_s, walk.push_duration_s)
    assert offline["push_force_n"] == (walk.push_force_n, 0.0)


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
    run, s, hip_vx = _push_start(1, push_force_n=(100.0, 0.0), push_duration_s=0.25)
    assert hip_vx < 0.38
    assert not s["fell"] and run.commutation.backward_steps == 1
