"""A starved walk monitor loses nothing: in lockstep the bridge holds the loop for it.

`rabbit walk` watches the run in its own process (graph/monitor.py, normal scheduling). A loaded
machine can starve that process for seconds while the graph's processes run on; the bridge then
holds sample k while the monitor is more than ``monitor_window_cycles`` samples behind (its
progress on /rabbit/monitor/progress), as it does for the recorder. The test starves the monitor
for real: SIGSTOP on the `rabbit walk` process alone (the bridge, the nodes and the recorder are
its children, in sessions of their own, and keep running) for STOP_S mid-walk, then SIGCONT; the
walk must lose nothing and its summary count the steps and samples the recording holds (when it
decides the walk is over the monitor stops the bridge and consumes what it had published).
Without the monitor's flow control the bridge ran thousands of cycles ahead during the stop: with
3 s the recording held 6 steps more than the summary (37 against 31) in one run, with 5 s the monitor
lost 886 truth samples and a phase; and the recording always ran on past the summary's last cycle.
"""
import json
import os
import signal
import subprocess
import time

import pytest

from walking import recorded_walk

pytestmark = pytest.mark.graph

STOP_S = 5.0   # [s]: on this 2-core machine under others' load, past what the middleware keeps (2000)


def _wait_for_line(path, text: str, proc, timeout_s: float = 120.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        try:
            if text in path.read_text(errors="replace"):
                return
        except OSError:
            pass
        time.sleep(0.1)
    raise AssertionError(f"no {text!r} in {path} within {timeout_s:.0f} s")


def test_a_monitor_stopped_for_5_s_mid_walk_misses_no_message_and_counts_the_bags_steps(tmp_path, ros_domain):
    summary, bag, logs = tmp_path / "s.json", tmp_path / "walk.mcap", tmp_path / "logs"
    proc = subprocess.Popen(["rabbit", "walk", "--steps", "30", "--start", "orbit", "--container", "composed", "-q",
                             "--summary", str(summary), "--record", str(bag), "--log-dir", str(logs)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    stopped = False
    try:
        _wait_for_line(logs / "sim_bridge.log", "start signal received", proc)
        time.sleep(3.0)   # walking (from the orbit): a few steps in
        assert proc.poll() is None, proc.communicate()
        os.kill(proc.pid, signal.SIGSTOP)   # the monitor's process only: the graph runs on
        stopped = True
        time.sleep(STOP_S)
        os.kill(proc.pid, signal.SIGCONT)
        stopped = False
        out, err = proc.communicate(timeout=600)
    finally:
        if stopped:
            os.kill(proc.pid, signal.SIGCONT)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 0, err[-3000:]
    s = json.loads(summary.read_text())
    rep = recorded_walk(bag)
    final = s["bridge_final"]
    print(f"walk: {s['steps']} steps to cycle {s['cycles']} in {s['wall_time_s']:.1f} s, end {s['end_reason']} "
          f"at {s.get('end_cycle')}; monitor {s['monitor']}; bag: {rep['steps']} steps, {rep['cycles_recorded']} "
          f"cycles; bridge: cycle {final['cycle']}, holds {final.get('flow_control_holds')}")
    assert s["end_reason"] == "steps" and not s["fell"], s["fall_reason"]
    # nothing the monitor needs was lost while it was stopped
    assert s["impacts_without_truth"] == 0
    assert s["monitor"]["phase_gaps"] == 0
    assert s["monitor"]["truth_messages"] >= s["cycles"]
    assert s["recording"]["lost"] == {}, s["recording"]
    # the walk consumed what the recording holds: it stopped the bridge, at most its window past the decision;
    # its steps end at the 30th impact, the recording's steps past it are counted apart
    assert s["steps"] == 30 and s["end_cycle"] == s["impact_cycles"][-1]
    assert rep["steps"] == s["steps"] + s["steps_after_end"], (rep, s["steps"], s["steps_after_end"])
    assert rep["cycles_recorded"] == s["cycles"] == final["samples_published"]
    assert s["monitor"]["consumed_all"], s["monitor"]
    m = s["monitor"]
    assert 0 <= s["cycles_after_end"] <= m["window_cycles"] + 1 + m["decision_cycle"] - s["end_cycle"], (s, m)
    # the bridge held the loop for the monitor (5 s at hundreds of cycles a second: far past the window)
    assert final["flow_control_holds"]["monitor"] >= 1, final


def test_a_walk_of_n_steps_counts_n_steps_when_more_impacts_land_past_the_decision(tmp_path, ros_domain, monkeypatch):
    """`rabbit walk --steps N` ends at the Nth step's impact, whatever the bridge publishes after the
    decision. The bridge may run up to its monitor window past the monitor's last progress report (it
    stops on /rabbit/sim/stop only when that arrives), and the window is more than a step (~346 cycles
    on the 0.75 m/s gait): an impact there made a 100-step walk report 101 steps, and its speed, step
    lengths and theta-dot lists one step more. Forced here, deterministically: the monitor waits before
    the stop until the bridge holds at the end of its window (lockstep: the same cycles in every run),
    and the window is 800 samples, so impacts certainly land in it. Before the fix the summary counted
    them (N + 2 steps with N = 2)."""
    from rabbit_control.graph import bringup
    from rabbit_control.graph.monitor import walk_figures
    from rabbit_control.recording.reader import BagReader
    from rabbit_control.report.data import load_run
    from rabbit_control.report.truth import impacts, state_track
    from rabbit_description.model import RabbitModel
    from rabbit_description.parameters import load_parameters
    from walking import walk

    window = 800
    monkeypatch.setattr(bringup, "MONITOR_WINDOW_CYCLES", window)
    stop_and_consume = bringup._stop_and_consume
    held = {}

    def stop_when_the_bridge_holds(group, executor, latest, seen, progress, *args, **kw):
        progress["frozen"] = True   # no further report: the bridge publishes up to reported + window
        target = progress["reported"] + window
        deadline = time.monotonic() + 120.0
        while seen["truth"] < target and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        held.update(reported=progress["reported"], target=target, truth=seen["truth"])
        return stop_and_consume(group, executor, latest, seen, progress, *args, **kw)

    monkeypatch.setattr(bringup, "_stop_and_consume", stop_when_the_bridge_holds)
    n = 2
    bag = tmp_path / "walk.mcap"
    s = walk(tmp_path, "overshoot", steps=n, start="orbit", container="composed", record=str(bag))
    print(f"walk: {s['steps']} steps at {s['impact_cycles']}, end {s['end_reason']} at {s.get('end_cycle')}, "
          f"{s['cycles']} cycles; after the end {s.get('cycles_after_end')} cycles, impacts at "
          f"{s.get('impact_cycles_after_end')}; monitor {s['monitor']}; held {held}")
    assert held["truth"] == held["target"], held   # the bridge ran its whole window past the last report
    assert s["end_reason"] == "steps" and not s["fell"], s["fall_reason"]
    # what the user asked: N steps, and every figure of steps made of those N
    assert s["steps"] == n, s["impact_cycles"]
    assert len(s["impact_cycles"]) == len(s["theta_dot_minus"]) == len(s["step_lengths_m"]) == n
    assert s["end_cycle"] == s["impact_cycles"][-1]
    # what the recording holds past the end, said apart
    after = s["impact_cycles_after_end"]
    assert s["steps_after_end"] == len(after) >= 1 and all(c > s["end_cycle"] for c in after), after
    assert s["cycles_after_end"] == s["cycles"] - 1 - s["end_cycle"] >= window - 50
    assert s["cycles"] == s["bridge_final"]["samples_published"] and s["monitor"]["consumed_all"], s["monitor"]
    rec = load_run(BagReader(bag))
    model = RabbitModel(load_parameters())
    recorded = impacts(rec, model, state_track(rec))
    assert [i.cycle for i in recorded] == s["impact_cycles"] + after
    walked = walk_figures([i for i in recorded if i.cycle <= s["end_cycle"]], s["settle_steps"])
    assert walked["steps"] == n and walked["mean_speed_mps"] == pytest.approx(s["mean_speed_mps"], rel=1e-9)
