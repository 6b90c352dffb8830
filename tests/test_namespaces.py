"""Two robots in one ROS domain (issue #15 item 6): the graph's topic names are relative
(rabbit_runtime.topics), so `rabbit walk --namespace NS` -- every process started with
``-r __ns:=NS`` -- moves a whole graph, its clock included, under NS.

Two lockstep walks run at the same time in ONE domain, /robot1 (four node processes) and
/robot2 (the composed control_container), on different gaits so that a message of one
graph reaching the other would change its commands. Each graph's recorded commands must be
exactly its offline loop's (rabbit_control.graph.offline.OfflineRun, as tests/test_walk.py):
neither saw the other's messages, nor the other's clock. The domain, watched while they
walk, holds the namespaced topics and service only (and the domain's own /rosout,
/parameter_events, /diagnostics): nothing of either graph on /rabbit/... or /clock.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from rabbit_runtime import topics

pytestmark = [pytest.mark.graph, pytest.mark.slow]

STEPS = 4   # walk_1p00 takes its 3rd step before cycle 1000; the recording ends with the walk
ROBOTS = {"/robot1": {"container": "processes", "gait": "walk_0p75"},
          "/robot2": {"container": "composed", "gait": "walk_1p00"}}
DOMAIN_WIDE = {"/rosout", "/parameter_events", topics.DIAGNOSTICS}


def _walk(ns: str, tmp: Path, container: str, gait: str) -> tuple:
    from walking import spawn_walk
    return spawn_walk(tmp, ns.strip("/"), ["--namespace", ns, "--steps", str(STEPS), "--start", "orbit",
                                           "--container", container, "--gait", gait, "--timeout", "900"])


def _watch_domain(procs) -> tuple:
    """Every topic and service seen in the domain while ``procs`` run (polled until they have ended)."""
    import rclpy
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("namespace_watch", context=ctx, start_parameter_services=False, enable_rosout=False)
    from rclpy.executors import SingleThreadedExecutor
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    seen_topics, seen_services = set(), set()
    try:
        while any(p.poll() is None for p in procs):
            executor.spin_once(timeout_sec=0.1)
            seen_topics |= {n for n, _ in node.get_topic_names_and_types()}
            seen_services |= {n for n, _ in node.get_service_names_and_types()}
            time.sleep(0.1)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    return seen_topics, seen_services


def _offline_commands(gait_name: str, n_cycles: int) -> list:
    from walking import offline_commands
    return offline_commands(gait_name, n_cycles)


def test_two_namespaced_lockstep_graphs_share_a_domain_and_never_cross(tmp_path, ros_domain):
    from rabbit_control.recording.metadata import NAMESPACE_METADATA
    from rabbit_control.recording.reader import BagReader
    from walking import commands

    started = {ns: _walk(ns, tmp_path, **cfg) for ns, cfg in ROBOTS.items()}
    try:
        seen_topics, seen_services = _watch_domain([p for p, _ in started.values()])
    finally:
        for p, out in started.values():
            if p.poll() is None:
                p.kill()
            p.wait()
            out.close()
    for ns, (p, _) in started.items():
        name = ns.strip("/")
        assert p.returncode == 0, (tmp_path / f"{name}.out").read_text()[-3000:]

    runs = {}
    for ns, cfg in ROBOTS.items():
        name = ns.strip("/")
        summary = json.loads((tmp_path / f"{name}.json").read_text())
        assert summary["namespace"] == ns and summary["ros_domain_id"] == ros_domain
        assert not summary["fell"] and summary["steps"] >= STEPS, summary
        assert summary["bridge"]["commands_rejected"] == 0, summary["bridge"]
        bag = tmp_path / f"{name}.mcap"
        # (a) each graph computed exactly its own offline loop: no message, no clock of the other graph
        ros = commands(bag)
        offline = _offline_commands(cfg["gait"], len(ros))
        n = min(len(ros), len(offline))
        assert n > 1000, (len(ros), len(offline))
        assert [c[1] for c in ros[:n]] == offline[:n], f"{ns}: the commands differ from the offline loop's"
        runs[ns] = [c[1] for c in ros[:n]]
        # the recording holds its own graph, stored under the default-namespace names, and says where it ran
        reader = BagReader(bag)
        assert reader.metadata.get(NAMESPACE_METADATA) == {"namespace": ns}
        assert set(topics.absolute.PER_CYCLE) <= set(reader.topics)
        assert not [t for t in reader.topics if t.startswith("/robot")], sorted(reader.topics)
    n = min(len(r) for r in runs.values())
    assert runs["/robot1"][:n] != runs["/robot2"][:n]   # two different walks: a crossed message would show

    # (b) the domain held the namespaced names only
    for ns in ROBOTS:
        wanted = {topics.resolve(t, ns) for t in (topics.CLOCK, *topics.CONTROL_PATH, topics.SIM_JOINT_STATES,
                                                  topics.SIM_STATUS, topics.HZD_STATUS, topics.RECORDER_PROGRESS)}
        assert wanted <= seen_topics, sorted(wanted - seen_topics)
        assert topics.resolve(topics.SWITCH_GAIT, ns) in seen_services
    outside = sorted(t for t in seen_topics if t not in DOMAIN_WIDE and not t.startswith(("/robot1/", "/robot2/")))
    assert outside == [], f"topics outside the two namespaces: {outside}"
    assert not set(topics.absolute.GRAPH_NAMES) & (seen_topics | seen_services)
    stray = sorted(s for s in seen_services if not s.startswith(("/robot1/", "/robot2/", "/namespace_watch/")))
    assert stray == [], f"services outside the two namespaces: {stray}"
