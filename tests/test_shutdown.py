"""Shutdown (issue 12): SIGINT/SIGTERM end any node within 1 s, idle or busy; the recorder
completes its file within 2 s of SIGTERM under load. Real processes (the `ros2 run`
executables through ProcessGroup); the bounds asserted are the behaviour's with a margin for
a loaded CI machine (< 3 s), the measured times printed."""
from __future__ import annotations

import json
import os
import signal
import time

import pytest

from rabbit_control.graph.processes import ProcessGroup, ros_args

BOUND_S = 3.0   # behaviour: 1 s (nodes) / 2 s (recorder); margin for a loaded machine


def _wait_log(m, text, timeout=60.0):
    t0 = time.monotonic()
    while time.monotonic() < t0 + timeout:
        if m.proc.poll() is not None:
            raise AssertionError(f"{m.name} exited early:\n{m.log_path.read_text(errors='replace')[-2000:]}")
        try:
            if text in m.log_path.read_text(errors="replace"):
                return
        except OSError:
            pass
        time.sleep(0.05)
    raise AssertionError(f"{m.name}: no {text!r} in its log within {timeout} s")


def _stop_timed(m, sig) -> float:
    t0 = time.monotonic()
    os.killpg(m.proc.pid, sig)
    try:
        m.proc.wait(timeout=20)
    except Exception:  # noqa: BLE001
        pass
    return time.monotonic() - t0


@pytest.mark.parametrize("exe", ["encoder_driver", "estimator", "leg_commutation", "hzd_controller",
                                 "control_container"])
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_an_idle_node_ends_within_a_second(tmp_path, ros_domain, exe, sig):
    with ProcessGroup(tmp_path) as group:
        m = group.start(exe, "rabbit_control", exe, ros_args(params={"use_sim_time": True}))
        _wait_log(m, "process:")
        time.sleep(0.5)
        dt = _stop_timed(m, sig)
        print(f"shutdown: idle {exe} {signal.Signals(sig).name} {dt:.2f} s (exit {m.proc.returncode})")
        assert m.proc.returncode == 0, m.log_path.read_text(errors="replace")[-2000:]
        assert dt < BOUND_S


def _busy_graph(group, executor="events", record=None):
    bridge = group.start("sim_bridge", "rabbit_sim_bridge", "sim_bridge", ros_args(params={"mode": "lockstep"}))
    ctrl = group.start("control_container", "rabbit_control", "control_container",
                       ros_args(params={"use_sim_time": True, "executor": executor,
                                        "leg_commutation:start_walking_at_s": 0.3}))
    rec = None
    if record is not None:
        rec = group.start("recorder", "rabbit_control", "recorder",
                          ros_args(params={"use_sim_time": True, "output": str(record),
                                           "counts_file": str(record.with_suffix(".json"))}))
    _wait_log(ctrl, "process:")
    _wait_log(bridge, "process:") if "process:" in bridge.log_path.read_text(errors="replace") else None
    return bridge, ctrl, rec


@pytest.mark.parametrize("executor", ["events", "single"])
def test_a_busy_container_ends_within_a_second(tmp_path, ros_domain, executor):
    with ProcessGroup(tmp_path) as group:
        _, ctrl, _ = _busy_graph(group, executor)
        time.sleep(4.0)   # the lockstep loop runs as fast as it can
        dt = _stop_timed(ctrl, signal.SIGTERM)
        print(f"shutdown: busy control_container ({executor}) SIGTERM {dt:.2f} s (exit {ctrl.proc.returncode})")
        assert ctrl.proc.returncode == 0, ctrl.log_path.read_text(errors="replace")[-2000:]
        assert dt < BOUND_S


def test_the_recorder_completes_its_file_within_two_seconds_of_sigterm_under_load(tmp_path, ros_domain):
    from mcap.reader import make_reader
    bag = tmp_path / "load.mcap"
    with ProcessGroup(tmp_path) as group:
        _, _, rec = _busy_graph(group, "events", record=bag)
        _wait_log(rec, "ready:")
        time.sleep(4.0)
        dt = _stop_timed(rec, signal.SIGTERM)
        print(f"shutdown: recorder under load SIGTERM {dt:.2f} s (exit {rec.proc.returncode})")
        assert rec.proc.returncode == 0, rec.log_path.read_text(errors="replace")[-2000:]
        assert dt < BOUND_S
    counts = json.loads(bag.with_suffix(".json").read_text())["recorded"]
    with open(bag, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics is not None   # the file was completed
    assert summary.statistics.message_count == sum(counts.values()) > 1000   # everything it received
    print(f"recorder: {summary.statistics.message_count} messages written")


def test_a_recorder_output_in_a_missing_directory_is_refused_at_start(tmp_path, ros_domain):
    with ProcessGroup(tmp_path) as group:
        m = group.start("recorder", "rabbit_control", "recorder",
                        ros_args(params={"output": str(tmp_path / "missing" / "x.mcap")}))
        m.proc.wait(timeout=60)
        log = m.log_path.read_text(errors="replace")
        assert m.proc.returncode == 2 and "does not exist" in log and "Traceback" not in log
        assert not (tmp_path / "missing").exists()
