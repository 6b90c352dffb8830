"""The graph's own readers take the lockstep control path best effort on one host (rabbit_runtime.qos).

A lockstep walk (one process per node, recorded) is watched from the same domain while it runs: every
subscription of the control nodes and the bridge on a control-path topic is BEST_EFFORT, every
publisher on those topics stays RELIABLE, and the recorder's subscriptions stay RELIABLE (a reliable
reader still matches, and loses nothing: the recording holds every cycle). The same walk with
``lockstep_readers=reliable`` on every node (the QoS before, and what ``auto`` picks off the one-host
profile) subscribes reliably; both walks' recorded commands equal the offline loop's bit for bit: the
QoS changes what Fast DDS does per message, never a number.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import pytest

from rabbit_runtime import topics
from rabbit_runtime.qos import control_reader_qos, lockstep_readers_reliable
from rclpy.qos import ReliabilityPolicy

pytestmark = [pytest.mark.graph, pytest.mark.slow]

STEPS = 3
NODES = ("sim_bridge", "encoder_driver", "estimator", "leg_commutation", "hzd_controller")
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
    argv = [sys.executable, "-m", "rabbit_control.cli", "walk", "--steps", str(STEPS), "--start", "orbit",
            "--container", "processes", "--record", str(tmp / f"{name}.mcap"), "--summary", str(tmp / f"{name}.json"),
            "--log-dir", str(tmp / f"logs-{name}"), "--timeout", "600", "-q", *extra]
    out = open(tmp / f"{name}.out", "w")
    return subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, env=dict(os.environ)), out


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


def _offline_commands(n_cycles: int) -> list:
    from rabbit_control.graph.offline import OfflineRun
    from rabbit_control.graph.scenario import Scenario
    from rabbit_control.hzd.gait import library_gait_path, load_gait
    from rabbit_description.parameters import load_parameters
    p = load_parameters()
    run = OfflineRun(load_gait(library_gait_path("walk_0p75"), expected_fingerprint=p.fingerprint()), p,
                     scenario=Scenario(start="orbit"))
    run.run(steps=100, max_time_s=n_cycles * 0.0015)
    return [tuple(float(x) for x in e) for e in run.commands]


@pytest.mark.parametrize("variant", ["auto", "reliable"])
def test_lockstep_readers_qos_on_the_wire_and_the_same_commands(tmp_path, ros_domain, variant):
    from walking import commands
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

    graph_readers = {k: v for k, v in seen.items() if k[1] == "sub" and (k[2] in NODES or k[2] == MONITOR)}
    pubs = {k: v for k, v in seen.items() if k[1] == "pub"}
    recorder = {k: v for k, v in seen.items() if k[1] == "sub" and "recorder" in k[2]}
    # every watched topic has a graph reader (a control node or the monitor), a publisher and the recorder on it
    assert {k[0] for k in graph_readers} == set(WATCHED), sorted(seen)
    assert {k[0] for k in pubs} == set(WATCHED) and {k[0] for k in recorder} == set(WATCHED), sorted(seen)
    assert {k[2] for k in graph_readers} == {*NODES, MONITOR}, sorted(graph_readers)
    want = "BEST_EFFORT" if variant == "auto" else "RELIABLE"
    assert set(graph_readers.values()) == {want}, graph_readers
    assert set(pubs.values()) == {"RELIABLE"}, pubs
    assert set(recorder.values()) == {"RELIABLE"}, recorder

    # the recording holds every cycle's command, equal to the offline loop's bit for bit
    ros = commands(tmp_path / f"{variant}.mcap")
    offline = _offline_commands(len(ros))
    n = min(len(ros), len(offline))
    assert n > 1000, (len(ros), len(offline))
    assert [c[0] for c in ros[:n]] == list(range(n)), "a cycle is missing from the recording"
    assert [c[1] for c in ros[:n]] == offline[:n], "the commands differ from the offline loop's"
