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
