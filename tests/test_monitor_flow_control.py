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
    # the walk counted what the recording holds: it stopped the bridge, at most its window past the decision
    assert rep["steps"] == s["steps"], (rep, s["steps"])
    assert rep["cycles_recorded"] == s["cycles"] == final["samples_published"]
    assert s["monitor"]["consumed_all"], s["monitor"]
    assert 0 <= s["cycles_after_end"] <= s["monitor"]["window_cycles"] + 1
    # the bridge held the loop for the monitor (5 s at hundreds of cycles a second: far past the window)
    assert final["flow_control_holds"]["monitor"] >= 1, final
