"""RABBIT walks: the whole graph (bridge + four control nodes as ROS 2 processes) in lockstep.

One recorded 100-step walk from the seed's push start is shared by the tests that read
it; the gait-switch and determinism runs are their own.
"""

import pytest

from walking import commands, cycles_of, speed_between, walk

pytestmark = pytest.mark.graph

NODES = ("encoder_driver", "estimator", "leg_commutation", "hzd_controller")


@pytest.fixture(scope="module")
def hundred_steps(tmp_path_factory, request):
    from rabbit_control.graph.domain import allocate_domain_id
    import os
    tmp = tmp_path_factory.mktemp("walk100")
    with allocate_domain_id() as domain:
        saved = os.environ.get("ROS_DOMAIN_ID")
        os.environ["ROS_DOMAIN_ID"] = str(domain)
        try:
            s = walk(tmp, "100", steps=100, container="composed", record=str(tmp / "walk.mcap"))
        finally:
            os.environ.pop("ROS_DOMAIN_ID") if saved is None else os.environ.__setitem__("ROS_DOMAIN_ID", saved)
    s["bag"] = tmp / "walk.mcap"
    return s


def test_walks_100_consecutive_steps_without_a_fall(hundred_steps):
    s = hundred_steps
    assert not s["fell"], s["fall_reason"]
    assert s["steps"] == 100 and s["end_reason"] == "steps"
    assert s["impacts_without_truth"] == 0


def test_mean_speed_and_step_length_within_5_percent_of_the_design(hundred_steps):
    s = hundred_steps
    assert s["mean_speed_mps"] == pytest.approx(s["design_speed_mps"], rel=0.05)
    assert s["mean_step_length_m"] == pytest.approx(s["design_step_length_m"], rel=0.05)


def test_pre_impact_theta_dot_converges_after_the_push_start(hundred_steps):
    """Step-to-step change of pre-impact theta-dot under 1 % from step 20 on (seed: the push reaches
    the basin of attraction; the HZD orbit is exponentially stable, delta^2 < 1)."""
    changes = hundred_steps["theta_dot_minus_rel_change"]
    assert len(changes) >= 99
    assert max(changes[19:]) < 0.01, [round(c, 4) for c in changes[19:30]]
    assert all(t > 0 for t in hundred_steps["theta_dot_minus"][19:])  # walking forward


def test_virtual_constraints_tracked_to_under_0p02_rad_rms_in_steady_state(hundred_steps):
    s = hundred_steps
    assert s["tracking_samples"] > 20000
    assert s["tracking_rms_rad"] < 0.02


def test_no_message_lost_between_the_graph_and_the_recorder(hundred_steps):
    from rabbit_msgs.msg import MotorCommand, RawSensors
    rec = hundred_steps["recording"]
    assert rec["lost"] == {}, rec
    n = rec["published_per_cycle_topic"]
    assert rec["recorded"]["/rabbit/hw/sensors"] >= n - 1
    bag = hundred_steps["bag"]
    for topic, typ in (("/rabbit/hw/sensors", RawSensors), ("/rabbit/hw/command", MotorCommand)):
        cyc = cycles_of(bag, topic, typ)
        assert cyc == list(range(len(cyc))), f"{topic}: cycles not consecutive from 0"


def test_gait_switch_0p50_to_0p75_to_1p00_while_walking(tmp_path, ros_domain):
    """PD with the nominal torque fed forward: plain PD walks the 0.5 m/s gait ~17 % slow (README, Results)."""
    s = walk(tmp_path, "switch", steps=48, container="composed", gait="walk_0p50", start="orbit",
             gait_schedule=[(16, "walk_0p75"), (32, "walk_1p00")], settle_steps=1,
             node_params={"hzd_controller": {"pd_feedforward": True}})
    assert not s["fell"], s["fall_reason"]
    assert [sw["accepted"] for sw in s["gait_switches"]] == [True, True], s["gait_switches"]
    after = [sw["after_step"] for sw in s["gait_switches"]]
    segments = [(6, after[0]), (after[0] + 8, after[1]), (after[1] + 8, 48)]
    speeds = [speed_between(s, a, b) for a, b in segments]
    for v, design in zip(speeds, (0.50, 0.75, 1.00)):
        assert v == pytest.approx(design, rel=0.06), speeds
    assert speeds[0] < speeds[1] < speeds[2]


def test_two_lockstep_runs_and_both_arrangements_give_identical_motor_commands(tmp_path, ros_domain):
    runs = {}
    for name, container in (("a", "processes"), ("b", "processes"), ("c", "composed")):
        bag = tmp_path / f"{name}.mcap"
        s = walk(tmp_path, name, steps=4, container=container, record=str(bag), start="orbit")
        assert not s["fell"]
        runs[name] = commands(bag)
        # the CPU per cycle of every process the walk started, and of its monitor, over the walking window
        started = {"sim_bridge", "recorder", *(NODES if container == "processes" else ("control_container",))}
        cpu = s["cpu_us_per_cycle"]
        assert set(cpu) == {*started, "monitor (this process)"}, (container, cpu)
        assert all(v > 0 for v in cpu.values()), (container, cpu)
        assert 0 < s["cpu_window_cycles"] < s["cycles"], (container, s["cpu_window_cycles"], s["cycles"])
    n = min(len(r) for r in runs.values())
    assert n > 1000
    assert [c[0] for c in runs["a"][:n]] == list(range(n))
    assert runs["a"][:n] == runs["b"][:n], "two runs of the same graph differ"
    assert runs["a"][:n] == runs["c"][:n], "processes and composed arrangements differ"
    assert any(abs(e) > 1.0 for c in runs["a"][:n] for e in c[1])  # the commands are not trivially zero


def test_the_ros_graph_computes_exactly_what_the_cores_compute_in_one_loop(tmp_path, ros_domain):
    """The lockstep graph adds transport, never arithmetic: its commands equal the offline loop's bit for bit."""
    from rabbit_control.graph.offline import OfflineRun
    from rabbit_control.graph.scenario import Scenario
    from rabbit_control.hzd.gait import library_gait_path, load_gait
    from rabbit_description.parameters import load_parameters
    from rabbit_control.graph.bringup import WalkOptions
    opt = WalkOptions()
    bag = tmp_path / "g.mcap"
    s = walk(tmp_path, "g", steps=3, container="composed", record=str(bag), start="orbit")
    assert not s["fell"]
    ros = commands(bag)
    p = load_parameters()
    run = OfflineRun(load_gait(library_gait_path(opt.gait), expected_fingerprint=p.fingerprint()), p,
                     scenario=Scenario(start="orbit"))
    run.run(steps=3, max_time_s=len(ros) * 0.0015)
    offline = [tuple(float(x) for x in e) for e in run.commands]
    n = min(len(ros), len(offline))
    assert n > 1000
    assert [c[1] for c in ros[:n]] == offline[:n]


def test_report_draws_every_figure_from_a_real_recording(hundred_steps, tmp_path):
    from rabbit_control.report.build import build_report
    rep = build_report(hundred_steps["bag"], tmp_path / "report", recover=False, gif=True, gif_frames=40)
    assert rep.skipped == {}, rep.skipped
    for name in ("joint_tracking", "torques", "limit_cycle", "poincare", "ground_forces", "stick_strip"):
        path = rep.written[name]
        assert path.stat().st_size > 10_000 and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    assert (tmp_path / "report" / "walk.gif").stat().st_size > 10_000
    # lockstep: the walk stops the bridge and consumes every sample it published, so the walk and the
    # recording hold the same samples; the walk's steps end at the 100th impact, and the recording's
    # impacts past it (the bridge's overshoot) are the summary's steps_after_end (graph/bringup.py)
    s = hundred_steps
    assert s["steps"] == 100 and s["end_cycle"] == s["impact_cycles"][-1]
    assert rep.summary["steps"] == s["steps"] + s["steps_after_end"]
    assert rep.summary["cycles_recorded"] == s["cycles"]
    # the same definition as the walk's (graph/monitor.py), over the same steps: the recording's up to the end
    from rabbit_control.graph.monitor import walk_figures
    from rabbit_control.recording.reader import BagReader
    from rabbit_control.report.data import load_run
    from rabbit_control.report.truth import impacts, state_track
    from rabbit_description.model import RabbitModel
    from rabbit_description.parameters import load_parameters
    run = load_run(BagReader(s["bag"]))
    recorded = impacts(run, RabbitModel(load_parameters()), state_track(run))
    assert [i.cycle for i in recorded] == s["impact_cycles"] + s["impact_cycles_after_end"]
    walked = walk_figures([i for i in recorded if i.cycle <= s["end_cycle"]], s["settle_steps"])
    assert walked["mean_speed_mps"] == pytest.approx(s["mean_speed_mps"], rel=1e-9)
    if s["steps_after_end"] == 0:
        assert rep.summary["mean_speed_mps"] == pytest.approx(s["mean_speed_mps"], rel=1e-9)
