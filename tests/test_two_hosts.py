"""The graph across two hosts (issue 14): the bridge in one network namespace, the control nodes
in another, joined by a veth pair; DDS over UDPv4 on that link only (no shared memory: the SHM
transport would bypass the link).

1. Lockstep: the commands recorded on the bridge's side equal the offline loop's bit for bit
   (the link adds transport, never arithmetic).
2. Real time: the bridge's final counters over the bare link, with ``tc netem delay 2ms loss 1%``
   (when the kernel has sch_netem; otherwise said and skipped), and with the link cut mid-run
   (``ip link set ... down``): the watchdog trips and the safe torque is applied.

Needs root (ip netns); skipped with the reason if ``ip netns add`` fails. Namespaces and links are
removed in a finally block. The figures are printed (docs/PERFORMANCE.md, "Across two hosts").
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.graph

ADDR = {"bridge": "10.200.0.1", "control": "10.200.0.2"}
PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>rabbit_udp_link</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList><address>{own}</address></interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="rabbit_link" is_default_profile="true">
      <rtps>
        <builtin>
          <initialPeersList>
            <locator><udpv4><address>{own}</address></udpv4></locator>
            <locator><udpv4><address>{peer}</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <userTransports><transport_id>rabbit_udp_link</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
"""

WATCH = textwrap.dedent("""
    import sys, time, rclpy
    from rabbit_msgs.msg import BridgeStatus
    from std_msgs.msg import Empty, String
    from rabbit_runtime import topics
    from rabbit_runtime.qos import latched_qos
    rclpy.init()
    n = rclpy.create_node("two_hosts_watch")
    target = int(sys.argv[1]); got = []
    n.create_subscription(BridgeStatus, topics.SIM_STATUS, lambda m: got.append(int(m.cycle)), latched_qos())
    if len(sys.argv) > 2 and sys.argv[2] == "start-when-recording":
        # as rabbit walk does: the bridge starts once the recorder has matched every recorded topic
        ready = []
        n.create_subscription(String, topics.RECORDER_READY, lambda m: ready.append(m.data), latched_qos())
        start = n.create_publisher(Empty, topics.SIM_START, latched_qos())
        end = time.monotonic() + 120.0
        while rclpy.ok() and not ready:
            assert time.monotonic() < end, "the recorder did not say ready within 120 s"
            rclpy.spin_once(n, timeout_sec=0.1)
        # ready is the recorder's view (its readers matched); give the writers across the link time
        # to match it too, as rabbit walk lets the endpoints settle before it starts the bridge
        settle = time.monotonic() + 1.0
        while time.monotonic() < settle:
            rclpy.spin_once(n, timeout_sec=0.1)
        start.publish(Empty())
    while rclpy.ok() and not (got and got[-1] >= target):
        rclpy.spin_once(n, timeout_sec=0.5)
    print("cycle", got[-1] if got else None)
""")


def sh(*cmd: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run(list(cmd), capture_output=True, text=True, check=check)


class Link:
    """Two namespaces joined by a veth pair: ``bridge`` 10.200.0.1/24, ``control`` 10.200.0.2/24."""

    def __init__(self) -> None:
        tag = f"{os.getpid() % 100000}"
        self.ns = {"bridge": f"rbt_br{tag}", "control": f"rbt_ct{tag}"}
        self.dev = {"bridge": f"rbva{tag}", "control": f"rbvb{tag}"}

    def up(self) -> None:
        for side in ("bridge", "control"):
            sh("ip", "netns", "add", self.ns[side])
        sh("ip", "link", "add", self.dev["bridge"], "type", "veth", "peer", "name", self.dev["control"])
        for side in ("bridge", "control"):
            ns, dev = self.ns[side], self.dev[side]
            sh("ip", "link", "set", dev, "netns", ns)
            sh("ip", "-n", ns, "addr", "add", f"{ADDR[side]}/24", "dev", dev)
            sh("ip", "-n", ns, "link", "set", "lo", "up")
            sh("ip", "-n", ns, "link", "set", dev, "up")
            sh("ip", "-n", ns, "route", "add", "224.0.0.0/4", "dev", dev)

    def down(self) -> None:
        for side in ("bridge", "control"):
            sh("ip", "netns", "del", self.ns[side], check=False)   # takes its end of the veth pair with it

    def netem(self, *args: str) -> subprocess.CompletedProcess:
        return sh("ip", "netns", "exec", self.ns["bridge"], "tc", "qdisc", "replace", "dev", self.dev["bridge"],
                  "root", "netem", *args, check=False)

    def clear_qdisc(self) -> None:
        sh("ip", "netns", "exec", self.ns["bridge"], "tc", "qdisc", "del", "dev", self.dev["bridge"], "root",
           check=False)

    def set_link(self, state: str) -> None:
        sh("ip", "-n", self.ns["bridge"], "link", "set", self.dev["bridge"], state)


class Procs:
    def __init__(self, link: Link, tmp: Path, domain: int) -> None:
        self.link, self.tmp, self.procs = link, tmp, {}
        self.env = {}
        for side in ("bridge", "control"):
            peer = "control" if side == "bridge" else "bridge"
            profile = tmp / f"fastdds_{side}.xml"
            profile.write_text(PROFILE.format(own=ADDR[side], peer=ADDR[peer]))
            env = dict(os.environ, ROS_DOMAIN_ID=str(domain), RABBIT_DDS_PROFILE="off",
                       FASTRTPS_DEFAULT_PROFILES_FILE=str(profile), ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET")
            env.pop("ROS_STATIC_PEERS", None)
            self.env[side] = env

    def start(self, name: str, side: str, argv) -> subprocess.Popen:
        log = open(self.tmp / f"{name}.log", "wb")
        p = subprocess.Popen(["ip", "netns", "exec", self.link.ns[side], *argv], env=self.env[side], stdout=log,
                             stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, start_new_session=True)
        log.close()
        self.procs[name] = p
        return p

    def stop(self, name: str, grace_s: float = 10.0):
        p = self.procs.pop(name, None)
        if p is None or p.poll() is not None:
            return None if p is None else p.returncode
        os.killpg(p.pid, signal.SIGTERM)
        try:
            return p.wait(timeout=grace_s)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            return p.wait(timeout=5)

    def stop_all(self) -> None:
        for name in list(self.procs):
            self.stop(name, grace_s=5.0)

    def log(self, name: str) -> str:
        return (self.tmp / f"{name}.log").read_text(errors="replace")[-3000:]


def _exe(pkg: str, name: str) -> str:
    from rabbit_control.graph.processes import resolve_executable
    return resolve_executable(pkg, name)


def _walk_params(mode: str, **bridge):
    from rabbit_control.graph.bringup import WalkOptions, graph_parameters
    from rabbit_control.graph.initial import initial_state
    from rabbit_control.graph.scenario import Scenario
    from rabbit_control.hzd.gait import library_gait_path, load_gait
    from rabbit_description.model import RabbitModel
    from rabbit_description.parameters import load_parameters
    opt = WalkOptions(mode=mode, scenario=Scenario(start="orbit"), record="two_hosts.mcap" if mode == "lockstep"
                      else None)
    p = load_parameters()
    gait_path = str(library_gait_path(opt.gait))
    gait = load_gait(gait_path, expected_fingerprint=p.fingerprint())
    q0, v0, c0 = initial_state(gait, "orbit", RabbitModel(p))
    params = graph_parameters(opt, gait_path, q0, v0, c0)
    params["sim_bridge"].update(wait_for_start=mode == "lockstep", start_delay_s=0.0, **bridge)
    return params, gait


@pytest.fixture
def link():
    probe = subprocess.run(["ip", "netns", "add", f"rbt_probe{os.getpid()}"], capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip(f"cannot create a network namespace (`ip netns add`: {probe.stderr.strip()}); "
                    "this test needs root and iproute2")
    subprocess.run(["ip", "netns", "del", f"rbt_probe{os.getpid()}"], capture_output=True)
    lk = Link()
    try:
        lk.up()
        yield lk
    finally:
        lk.down()


def _start_graph(procs: Procs, tmp: Path, params, name: str, *, record: Path = None):
    from rabbit_control.graph.bringup import write_params_file
    params = dict(params)
    final = tmp / f"{name}_bridge_final.json"
    params["sim_bridge"] = dict(params["sim_bridge"], final_status_file=str(final))
    if record is not None:
        params["recorder"] = dict(params["recorder"], output=str(record),
                                  counts_file=str(tmp / f"{name}_recorder_counts.json"))
    pf = write_params_file(tmp / f"{name}_params.yaml", params)
    if record is not None:   # on the bridge's host: the commands it records crossed the link
        procs.start("recorder", "bridge", [_exe("rabbit_control", "recorder"), "--ros-args", "-r",
                                           "__node:=recorder", "--params-file", str(pf)])
    procs.start("control_container", "control", [_exe("rabbit_control", "control_container"), "--ros-args",
                                                 "--params-file", str(pf)])
    procs.start("sim_bridge", "bridge", [_exe("rabbit_sim_bridge", "sim_bridge"), "--ros-args", "-r",
                                         "__node:=sim_bridge", "--params-file", str(pf)])
    return final


def test_lockstep_across_the_link_gives_the_offline_loops_commands(link, tmp_path, ros_domain):
    from rabbit_control.graph.offline import OfflineRun
    from rabbit_control.graph.scenario import Scenario
    from rabbit_description.parameters import load_parameters
    from walking import commands
    cycles = 1500
    params, gait = _walk_params("lockstep", max_cycles=cycles)
    procs = Procs(link, tmp_path, ros_domain)
    bag = tmp_path / "two_hosts.mcap"
    try:
        final = _start_graph(procs, tmp_path, params, "lockstep", record=bag)
        watch = subprocess.run(["ip", "netns", "exec", link.ns["bridge"], sys.executable, "-c", WATCH,
                                str(cycles), "start-when-recording"],
                               env=procs.env["bridge"], capture_output=True, text=True, timeout=600)
        assert watch.returncode == 0, watch.stderr[-2000:]
        procs.stop("sim_bridge")
        time.sleep(1.0)
        procs.stop("recorder", grace_s=120.0)
    finally:
        procs.stop_all()
    counters = json.loads(final.read_text())
    ros = commands(bag)
    p = load_parameters()
    run = OfflineRun(gait, p, scenario=Scenario(start="orbit"))
    run.run(steps=100, max_time_s=(ros[-1][0] + 2) * 0.0015)   # up to the last recorded cycle
    offline = [tuple(float(x) for x in e) for e in run.commands]   # index = cycle
    ros = [c for c in ros if c[0] < len(offline)]
    print(f"two hosts, lockstep: {len(ros)} commands recorded across the link, cycles {ros[0][0]}..{ros[-1][0]}, "
          f"compared with the offline loop's of the same cycles; bridge: samples {counters.get('samples_published')}, "
          f"applied {counters.get('commands_applied')}, re-published {counters.get('sensor_republishes')}")
    # the recorder may join a few commands late (its writers match across the link after it says ready);
    # from its first command on it must have every one, and each must be the offline loop's of its cycle
    assert ros[0][0] <= 5 and len(ros) >= cycles - 5, (ros[0][0], len(ros))
    assert [c[0] for c in ros] == list(range(ros[0][0], ros[0][0] + len(ros))), "a command lost mid-run"
    assert [c[1] for c in ros] == [offline[c[0]] for c in ros], "the commands across the link differ from the offline loop's"


def _realtime_run(link: Link, tmp: Path, domain: int, name: str, *, run_s: float, cut_after_s: float = 0.0):
    params, _ = _walk_params("realtime", watchdog_cycles=5)
    procs = Procs(link, tmp, domain)
    try:
        final = _start_graph(procs, tmp, params, name)
        # the first command starts sim time: wait until the bridge has a latency sample (status, latched)
        watch = subprocess.run(["ip", "netns", "exec", link.ns["bridge"], sys.executable, "-c", WATCH, "1"],
                               env=procs.env["bridge"], capture_output=True, text=True, timeout=120)
        assert watch.returncode == 0, watch.stderr[-2000:]
        if cut_after_s:
            time.sleep(cut_after_s)
            link.set_link("down")
            time.sleep(run_s - cut_after_s)
        else:
            time.sleep(run_s)
        rc = procs.stop("sim_bridge")
        assert final.exists(), f"bridge exit {rc}: " + procs.log("sim_bridge")
    finally:
        procs.stop_all()
        if cut_after_s:
            link.set_link("up")
    c = json.loads(final.read_text())
    ticks = int(c.get("realtime_ticks") or 0)
    fig = {k: c.get(k) for k in ("realtime_ticks", "commands_applied", "commands_missing", "commands_late",
                                 "latency_p50_ms", "latency_p99_ms", "latency_max_ms", "watchdog_trips",
                                 "cycles_under_watchdog")}
    fig["deadline_miss_ratio"] = int(c["commands_missing"]) / ticks if ticks else float("nan")
    print(f"two hosts, real time, {name}: " + ", ".join(
        f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}" for k, v in fig.items()))
    return fig


def test_real_time_across_the_link_delay_loss_and_a_cut(link, tmp_path, ros_domain):
    bare = _realtime_run(link, tmp_path, ros_domain, "bare link", run_s=8.0)
    # commands cross the link and are applied; how many in time depends on the machine's load (2 shared
    # cores: 11-59 % misses on one host too, docs/PERFORMANCE.md), so only the cut is asserted as a ratio
    assert bare["realtime_ticks"] > 1000 and bare["commands_applied"] > 0.1 * bare["realtime_ticks"]
    probe = link.netem("delay", "2ms", "loss", "1%")
    if probe.returncode != 0:
        print(f"two hosts: tc netem is not available here ({probe.stderr.strip()}: no sch_netem module); "
              "the delay/loss run is skipped, the link-cut run is asserted")
    else:
        try:
            slow = _realtime_run(link, tmp_path, ros_domain, "netem delay 2ms loss 1%", run_s=8.0)
        finally:
            link.clear_qdisc()
        assert slow["latency_p50_ms"] > bare["latency_p50_ms"] + 1.5   # ~2 ms each way the netem side sends
        assert slow["commands_missing"] > bare["commands_missing"]
    cut = _realtime_run(link, tmp_path, ros_domain, "link cut after 4 s", run_s=7.0, cut_after_s=4.0)
    assert cut["watchdog_trips"] >= 1, cut
    assert cut["cycles_under_watchdog"] > 1000, cut   # ~3 s of the safe torque: the link never came back
    assert cut["cycles_under_watchdog"] > 2 * bare["cycles_under_watchdog"], (cut, bare)
    assert cut["commands_missing"] > 1000
