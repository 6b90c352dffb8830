"""Network defaults that let no one in by accident: every socket of a node on loopback.

`ss -uapn` lists the UDP sockets of a running node process (started as `ros2 run` would,
with this environment's defaults, i.e. env.sh's). With the project's Fast DDS profile each is
bound to 127.0.0.1 (or joined to the discovery multicast group on loopback), none to 0.0.0.0
or an external address; without it (RABBIT_DDS_PROFILE=off, LOCALHOST discovery only) they are
not -- the test also shows that, so it would notice if the profile stopped being applied.
"""
import os
import re
import shutil
import subprocess
import time

import pytest

from rabbit_control.graph.processes import resolve_executable
from rabbit_runtime.network import is_loopback_profile, local_graph_environment

pytestmark = pytest.mark.skipif(shutil.which("ss") is None, reason="needs ss (iproute2)")


def _udp_addresses(pid: int) -> set:
    out = subprocess.run(["ss", "-uapnH"], capture_output=True, text=True, check=True).stdout
    addrs = set()
    for line in out.splitlines():
        if f"pid={pid}," in line:
            local = line.split()[3]            # State Recv-Q Send-Q Local:Port Peer:Port Process
            addrs.add(local.rsplit(":", 1)[0].strip("[]"))
    return addrs


def _node_sockets(env: dict, ros_domain: int) -> set:
    exe = resolve_executable("rabbit_control", "estimator")
    proc = subprocess.Popen([exe, "--ros-args", "-p", "use_sim_time:=true"], env=dict(env, ROS_DOMAIN_ID=str(ros_domain)),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        addrs: set = set()
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and len(addrs) < 3:   # the participant's sockets are up
            time.sleep(0.5)
            # the ros2-run executable re-executes itself once (the wheels' bootstrap): same pid, exec'd
            addrs = _udp_addresses(proc.pid)
        return addrs
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def test_a_node_binds_loopback_only_by_default(ros_domain):
    env = local_graph_environment()
    assert is_loopback_profile(env["FASTRTPS_DEFAULT_PROFILES_FILE"])
    addrs = _node_sockets(env, ros_domain)
    assert addrs, "no UDP socket seen"
    print(f"sockets with the loopback profile: {sorted(addrs)}")
    outside = {a for a in addrs if not (a.startswith("127.") or re.match(r"239\.255\.", a))}
    assert not outside, f"bound outside loopback: {sorted(outside)}"


def test_without_the_profile_the_sockets_bind_every_interface(ros_domain):
    env = {k: v for k, v in os.environ.items() if k != "FASTRTPS_DEFAULT_PROFILES_FILE"}
    env = local_graph_environment(dict(env, RABBIT_DDS_PROFILE="off", ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"))
    assert "FASTRTPS_DEFAULT_PROFILES_FILE" not in env
    addrs = _node_sockets(env, ros_domain)
    print(f"sockets with LOCALHOST discovery only: {sorted(addrs)}")
    assert "0.0.0.0" in addrs or any(not a.startswith("127.") for a in addrs)
