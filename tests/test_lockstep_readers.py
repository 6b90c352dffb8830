"""The control nodes and the bridge take the lockstep control path best effort on one host (rabbit_runtime.qos).

A lockstep walk (one process per node, recorded) is watched from the same domain while it runs: every
subscription of the control nodes and the bridge on a control-path topic is BEST_EFFORT, every
publisher on those topics stays RELIABLE, and the recorder's and the walk monitor's subscriptions stay
RELIABLE (a reliable reader still matches, and loses nothing: the recording holds every cycle). The
same walk with ``lockstep_readers=reliable`` on every node (the QoS before, and what ``auto`` picks off
the one-host profile) subscribes reliably; both walks' recorded commands equal the offline loop's bit
for bit: the QoS changes what Fast DDS does per message, never a number. And a best effort node stopped
for longer than Fast DDS's shared-memory health check (1 s), then continued, takes the loop up again:
the walk ends with every step, its commands the offline loop's.
"""
from __future__ import annotations

import json
import os
import subprocess
import time

import pytest

from rabbit_control.nodes.specs import CONTROL_NODES
from rabbit_runtime import topics
from rabbit_runtime.qos import control_reader_qos, lockstep_readers_reliable
from rclpy.qos import ReliabilityPolicy

pytestmark = [pytest.mark.graph, pytest.mark.slow]

STEPS = 3
NODES = ("sim_bridge", *CONTROL_NODES)
WATCHED = (*topics.CONTROL_PATH, topics.HZD_STATUS, topics.SIM_JOINT_STATES)   # the monitor reads the last two
MONITOR = "_rabbit_walk_takes"   # the walk monitor's per-cycle streams (rabbit_control.graph.bringup)


def test_auto_is_best_effort_with_the_one_host_profile_and_reliable_off_it():
    one_host = {"FASTRTPS_DEFAULT_PROFILES_FILE": "/x/rabbit_runtime/config/fastdds_loopback.xml"}
    assert lockstep_readers_reliable("auto", one_host) is False
    assert lockstep_readers_reliable("auto", {}) is True                       # RABBIT_DDS_PROFILE=off
    assert lockstep_readers_reliable("auto", {"FASTRTPS_DEFAULT_PROFILES_FILE": "/x/two_hosts.xml"}) is True
    assert lockstep_readers_reliable("reliable", one_host) is True
    assert lockstep_readers_reliable("best_effort", {}) is False
    with pytest.raises(ValueError, match="lockstep_readers"):
        lockstep_readers_reliable("sometimes", {})
    # lockstep: best effort unless reliable, the depth kept; real time: best effort, depth 1 either way
    be = control_reader_qos(lockstep=True, reliable=False)
    assert be.reliability == ReliabilityPolicy.BEST_EFFORT and be.depth == 2000
    assert control_reader_qos(lockstep=True, reliable=True).reliability == ReliabilityPolicy.RELIABLE
    for reliable in (False, True):
        rt = control_reader_qos(lockstep=False, reliable=reliable)
        assert rt.reliability == ReliabilityPolicy.BEST_EFFORT and rt.depth == 1


def _walk(tmp, name: str, extra=()):
    from walking import spawn_walk
    return spawn_walk(tmp, name, ["--steps", str(STEPS), "--start", "orbit", "--container", "processes",
                                  "--timeout", "600", *extra])


def _watch_endpoints(proc) -> dict:
    """{(topic, 'pub'|'sub', node name): reliability name} of every endpoint seen on WATCHED while it runs."""
    import rclpy
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("qos_watch", context=ctx, start_parameter_services=False, enable_rosout=False)
    seen: dict = {}
    try:
        while proc.poll() is None:
            for t in WATCHED:
                for kind, infos in (("pub", node.get_publishers_info_by_topic(t)),
                                    ("sub", node.get_subscriptions_info_by_topic(t))):
                    for i in infos:
                        if i.node_name == "_NODE_NAME_UNKNOWN_":   # discovered before its node's name
                            continue
                        seen[(t, kind, i.node_name)] = i.qos_profile.reliability.name
            time.sleep(0.2)
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    return seen


def _assert_offline_commands(bag) -> None:
    """The recording's commands are the offline loop's bit for bit, every cycle present (more than 1000)."""
    from walking import commands, offline_commands
    ros = commands(bag)
    offline = offline_commands("walk_0p75", len(ros))
    n = min(len(ros), len(offline))
    assert n > 1000, (len(ros), len(offline))
    assert [c[0] for c in ros[:n]] == list(range(n)), "a cycle is missing from the recording"
    assert [c[1] for c in ros[:n]] == offline[:n], "the commands differ from the offline loop's"


@pytest.mark.parametrize("variant", ["auto", "reliable"])
def test_lockstep_readers_qos_on_the_wire_and_the_same_commands(tmp_path, ros_domain, variant):
    extra = [] if variant == "auto" else [a for n in NODES for a in ("--set", f"{n}.lockstep_readers=reliable")]
    proc, out = _walk(tmp_path, variant, extra)
    try:
        seen = _watch_endpoints(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        out.close()
    assert proc.returncode == 0, (tmp_path / f"{variant}.out").read_text()[-3000:]
    summary = json.loads((tmp_path / f"{variant}.json").read_text())
    assert not summary["fell"] and summary["steps"] >= STEPS, summary

    graph_readers = {k: v for k, v in seen.items() if k[1] == "sub" and k[2] in NODES}
    monitor = {k: v for k, v in seen.items() if k[1] == "sub" and k[2] == MONITOR}
    pubs = {k: v for k, v in seen.items() if k[1] == "pub"}
    recorder = {k: v for k, v in seen.items() if k[1] == "sub" and "recorder" in k[2]}
    # the control path's topics each have a control reader; every watched topic a publisher and the recorder
    assert {k[0] for k in graph_readers} == set(topics.CONTROL_PATH), sorted(seen)
    assert {k[0] for k in pubs} == set(WATCHED) and {k[0] for k in recorder} == set(WATCHED), sorted(seen)
    assert {k[2] for k in graph_readers} == set(NODES), sorted(graph_readers)
    assert {k[0] for k in monitor} == {topics.PHASE, topics.HZD_STATUS, topics.HW_COMMAND, topics.SIM_JOINT_STATES}
    want = "BEST_EFFORT" if variant == "auto" else "RELIABLE"
    assert set(graph_readers.values()) == {want}, graph_readers
    assert set(pubs.values()) == {"RELIABLE"}, pubs
    assert set(recorder.values()) == {"RELIABLE"}, recorder
    assert set(monitor.values()) == {"RELIABLE"}, monitor

    # the recording holds every cycle's command, equal to the offline loop's bit for bit
    _assert_offline_commands(tmp_path / f"{variant}.mcap")


def test_a_best_effort_node_stopped_past_the_shared_memory_health_check_takes_the_loop_up_again(tmp_path, ros_domain):
    """The estimator of a lockstep walk is stopped (SIGSTOP) for 2.5 s, longer than Fast DDS's 1 s health check
    of a shared-memory listener, and continued: the walk ends with all its steps and its recorded commands are
    the offline loop's, every cycle present (the bridge re-published the waiting sample; each node re-sent its
    answer)."""
    import signal
    proc, out = _walk(tmp_path, "stopped", ["--steps", "25"])   # ~8500 cycles: still walking when stopped
    stopped = None
    try:
        params = tmp_path / "logs-stopped" / "params.yaml"
        pid = None
        deadline = time.monotonic() + 60.0
        while pid is None and time.monotonic() < deadline:
            assert proc.poll() is None, (tmp_path / "stopped.out").read_text()[-3000:]
            got = subprocess.run(["pgrep", "-f", f"__node:=estimator --params-file {params}"], capture_output=True,
                                 text=True).stdout.split()
            pid = int(got[0]) if got else None
            time.sleep(0.1)
        assert pid is not None, "no estimator process"
        bridge_log = tmp_path / "logs-stopped" / "sim_bridge.log"
        while "start signal received" not in (bridge_log.read_text(errors="replace") if bridge_log.exists() else ""):
            assert proc.poll() is None and time.monotonic() < deadline + 60.0, "the walk did not start"
            time.sleep(0.1)
        time.sleep(2.0)   # walking (from the orbit), ~1500 cycles in
        os.kill(pid, signal.SIGSTOP)
        stopped = pid
        time.sleep(2.5)
        os.kill(pid, signal.SIGCONT)
        stopped = None
        proc.wait(timeout=600)
    finally:
        if stopped:
            os.kill(stopped, signal.SIGCONT)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        out.close()
    assert proc.returncode == 0, (tmp_path / "stopped.out").read_text()[-3000:]
    summary = json.loads((tmp_path / "stopped.json").read_text())
    assert not summary["fell"] and summary["steps"] == 25, summary
    assert summary["bridge_final"]["sensor_republishes"] > 0, "not stopped while the loop waited for it"
    _assert_offline_commands(tmp_path / "stopped.mcap")
