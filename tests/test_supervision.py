"""Supervision from the outside: a frozen control graph is noticed and named, in lockstep and in
real time, and `rabbit walk` ends with a clear message and a non-zero exit (not a wall-clock
timeout minutes later).

Each test starts `rabbit walk` as a user would, finds the process of one control node by the run's
params file on its command line, stops it with SIGSTOP (a hung node: alive, silent) and watches
what the walk reports.
"""
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np

from rabbit_control.graph.monitor import TRUTH_FALL_HIP_M, WalkMonitor
from rabbit_description.model import RabbitModel
from rabbit_description.parameters import load_parameters


def test_the_monitor_declares_a_fall_from_the_ground_truth_alone():
    m = WalkMonitor(RabbitModel(load_parameters()))
    q = np.array([0.0, 0.76, 0.1, 0, 0, 0, 0])
    m.on_truth(10, q)
    assert not m.fell
    q[1] = TRUTH_FALL_HIP_M - 0.01
    m.on_truth(11, q)
    assert m.fell and "ground truth at cycle 11" in m.fall_reason and "hip at 0.44 m" in m.fall_reason
    m2 = WalkMonitor(RabbitModel(load_parameters()))
    m2.on_truth(5, np.array([0.0, 0.76, -0.9, 0, 0, 0, 0]))
    assert m2.fell and "torso pitch -0.90" in m2.fall_reason


def _pid_of(node: str, params_file: Path, timeout_s: float = 60.0) -> int:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for d in Path("/proc").iterdir():
            if not d.name.isdigit():
                continue
            try:
                argv = (d / "cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            if any(a.endswith(f"/{node}".encode()) for a in argv[:2]) and str(params_file).encode() in argv:
                return int(d.name)
        time.sleep(0.2)
    raise AssertionError(f"no process of {node} started from {params_file}")


def _walk(tmp_path, *args):
    log_dir = tmp_path / "logs"
    proc = subprocess.Popen(["rabbit", "walk", "--start", "orbit", "-q", "--log-dir", str(log_dir), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    return proc, log_dir / "params.yaml"


def _freeze(proc, node: str, params: Path, *, after_s: float):
    """SIGSTOP ``node``'s process ``after_s`` seconds into the walk; the walk's stderr and how long after
    the stop it ended. The stopped process is continued (and the walk killed) whatever happens."""
    stopped = None
    try:
        pid = _pid_of(node, params)
        time.sleep(after_s)
        assert proc.poll() is None, proc.communicate()
        os.kill(pid, signal.SIGSTOP)
        stopped, t_stop = pid, time.monotonic()
        _, err = proc.communicate(timeout=120)
        return err, time.monotonic() - t_stop
    finally:
        if stopped:
            try:
                os.kill(stopped, signal.SIGCONT)
            except ProcessLookupError:
                pass
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)


def test_a_hung_controller_in_lockstep_is_reported_as_a_stall_naming_what_the_bridge_waits_for(tmp_path):
    proc, params = _walk(tmp_path, "--steps", "200", "--stall-timeout", "5")
    err, elapsed = _freeze(proc, "hzd_controller", params, after_s=8.0)   # the graph walks a few steps first
    print(f"stall reported {elapsed:.1f} s after SIGSTOP: {err.strip()}")
    assert proc.returncode != 0
    assert "rabbit walk: stalled" in err and "/rabbit/phase" in err
    assert elapsed < 5.0 + 30.0, "reported within the stall timeout (and the shutdown), not at the wall-clock limit"


def test_a_frozen_control_graph_in_real_time_gets_the_watchdog_torque_and_the_fall_is_reported(tmp_path):
    import json
    summary = tmp_path / "s.json"
    # standing in the post-impact posture (no push, walking not enabled): on this shared 2-core VM a real-time
    # graph misses deadlines, and standing under held commands survives them where walking may not -- the
    # robot must still be up when the container is frozen, so that what follows is the watchdog's doing
    proc, params = _walk(tmp_path, "--mode", "realtime", "--container", "composed", "--duration", "60",
                         "--start", "rest", "--push", "0", "--set", "leg_commutation.start_walking_at_s=1000.0",
                         "--summary", str(summary))
    err, elapsed = _freeze(proc, "control_container", params, after_s=6.0)
    s = json.loads(summary.read_text())
    final = s.get("bridge_final") or {}
    print(f"ended {elapsed:.1f} s after SIGSTOP: {s['end_reason']}, fell {s['fell']} ({s.get('fall_reason')}), "
          f"stall {s.get('stall')}; watchdog trips {final.get('watchdog_trips')}, "
          f"cycles under watchdog {final.get('cycles_under_watchdog')}")
    assert proc.returncode != 0
    assert final.get("watchdog_trips", 0) >= 1 and final.get("cycles_under_watchdog", 0) > 0
    # the robot, damped but unactuated, goes down or the dead graph is named: either way, not a normal end
    assert s["fell"] or s["end_reason"] == "stalled", s
    assert elapsed < 40.0


def test_a_real_time_graph_stalled_longer_than_its_cycle_window_takes_up_the_loop_again(tmp_path):
    """One process per node in real time; the encoder driver, the first node of the loop, is stopped
    (SIGSTOP) for 0.25 s -- about 167 samples, more than the nodes' cycle window (64) -- and continued.
    Every node downstream then sees a jump of cycles longer than its window, and must take up the
    loop again: the bridge's watchdog clears, the robot stays up, and each node drops only the first
    cycles after the gap. Two things let a real-time window accept such a jump: a /clock reading
    that confirms it (lean.SampleClock.listen: here it came within one sample, one drop per input),
    and, since 67331b3, a run of three consecutive cycles (resync; rabbit_runtime/test/test_window.py)
    for when no /clock comes in time -- the start-up stall of `rabbit bench`'s processes walk in
    out/bench_s21d.json (22 Dec): the nodes dropped every fresh sample for 210 periods and the robot
    fell. That case needs the /clock reading to be slow, which this test cannot arrange: it passes at
    67331b3's parent too; what it guards is the stack's recovery from a stall, whichever path gives it.
    Standing (no push, walking not enabled), so that 0.25 s of damping torque does not bring the robot
    down whatever the machine's misses."""
    import json
    summary = tmp_path / "s.json"
    proc, params = _walk(tmp_path, "--mode", "realtime", "--container", "processes", "--duration", "14",
                         "--start", "rest", "--push", "0", "--set", "leg_commutation.start_walking_at_s=1000.0",
                         "--summary", str(summary))
    pid, stopped_for = None, None
    try:
        pid = _pid_of("encoder_driver", params)
        time.sleep(7.0)     # start-up and a few seconds of standing in real time
        assert proc.poll() is None, proc.communicate()
        os.kill(pid, signal.SIGSTOP)
        t0 = time.monotonic()
        time.sleep(0.25)
        os.kill(pid, signal.SIGCONT)
        stopped_for = time.monotonic() - t0
        pid = None
        _, err = proc.communicate(timeout=120)
    finally:
        if pid is not None:
            os.kill(pid, signal.SIGCONT)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    s = json.loads(summary.read_text())
    final = s["bridge_final"]
    longest = final["watchdog_longest"]
    ahead = {n: (tmp_path / "logs" / f"{n}.log").read_text().count("ahead of the loop")
             for n in ("encoder_driver", "estimator", "leg_commutation", "hzd_controller")}
    print(f"driver stopped {stopped_for:.3f} s; longest watchdog episode {longest}; trips {final['watchdog_trips']}, "
          f"{final['cycles_under_watchdog']} periods under it in all; 'ahead of the loop' drops {ahead}; "
          f"end {s['end_reason']}, fell {s['fell']}; misses {s.get('deadline_miss_ratio')}")
    # the stop covered more than the window (else this test tested nothing): the watchdog ran that long
    assert longest is not None and longest["periods"] > 64 + 5, longest
    # and the loop was taken up again: commands resumed after it, and the run ended with commands flowing
    assert longest["cleared"], longest
    assert not final["watchdog_active"], final
    assert s["end_reason"] == "duration" and not s["fell"], (s["end_reason"], s.get("fall_reason"), err)
    # a node drops at most the cycles before a run of three re-anchors its window (per input), not the rest
    assert all(n <= 2 * 3 for n in ahead.values()), ahead
