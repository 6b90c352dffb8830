"""Fast DDS shared memory left by dead processes is removed, a live process's is kept
(rabbit_runtime.network.remove_dead_shm_segments), in a directory of its own here and, for real,
after a process that held a participant is killed."""
import fcntl
import os
import subprocess
import sys
import time

from rabbit_runtime.network import remove_dead_shm_segments

HOLD = """
import fcntl, os, sys, time
fd = os.open(sys.argv[1], os.O_RDONLY | os.O_CREAT, 0o644)
fcntl.flock(fd, fcntl.LOCK_EX)
print("locked", flush=True)
time.sleep(60)
"""


def _segment(d, guid: str, size: int = 4096, *, age_s: float = 10.0) -> str:
    seg = d / f"fastrtps_{guid}"
    seg.write_bytes(b"\0" * size)
    lock = d / f"fastrtps_{guid}_el"
    lock.touch()
    t = time.time() - age_s
    os.utime(lock, (t, t))
    return str(lock)


def test_a_dead_owners_segment_goes_a_live_ones_stays(tmp_path):
    dead = _segment(tmp_path, "0123456789abcdef", 4 * 2**20)
    live = _segment(tmp_path, "fedcba9876543210")
    young = _segment(tmp_path, "00000000000000aa", age_s=0.0)      # a participant just starting elsewhere
    (tmp_path / "fastrtps_port7411").write_bytes(b"x")              # ports: per domain, reused, not touched
    (tmp_path / "fastrtps_nothex_el").touch()                       # not a segment's lock
    holder = subprocess.Popen([sys.executable, "-c", HOLD, live], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        out = remove_dead_shm_segments(str(tmp_path))
        assert out == {"removed": 1, "bytes": 4 * 2**20, "in_use": 1}, out
        left = sorted(p.name for p in tmp_path.iterdir())
        assert not os.path.exists(dead) and "fastrtps_0123456789abcdef" not in left and "fastrtps_0123456789abcdef_el" not in left
        assert {"fastrtps_fedcba9876543210", "fastrtps_fedcba9876543210_el", "fastrtps_00000000000000aa",
                "fastrtps_port7411", "fastrtps_nothex_el"} <= set(left), left
        holder.kill()                                                 # SIGKILL: the kernel drops its lock
        holder.wait()
        assert remove_dead_shm_segments(str(tmp_path))["removed"] == 1
        assert not os.path.exists(live) and os.path.exists(young)
    finally:
        holder.kill()
    # this process's own lock counts as in use too (flock: another open file description conflicts)
    mine = _segment(tmp_path, "1111111111111111")
    fd = os.open(mine, os.O_RDONLY)
    fcntl.flock(fd, fcntl.LOCK_EX)
    try:
        assert remove_dead_shm_segments(str(tmp_path))["in_use"] == 1 and os.path.exists(mine)
    finally:
        os.close(fd)


def test_a_directory_that_cannot_be_read_gives_zeros(tmp_path):
    assert remove_dead_shm_segments(str(tmp_path / "absent")) == {"removed": 0, "bytes": 0, "in_use": 0}


PROBE = ("import rclpy, time; rclpy.init(); n = rclpy.create_node('shm_probe'); "
         "Msg = __import__('std_msgs.msg', fromlist=['String']).String; {endpoint}; print('up', flush=True); "
         "time.sleep(60)")


def _probe(endpoint: str, domain: int, is_new) -> tuple:
    """A process with an rclpy node (a Fast DDS participant on shared memory, the graph's profile) and
    ``endpoint``, in ``domain``; returns it and the /dev/shm files it made that ``is_new`` picks (asserted
    non-empty). The caller kills it."""
    from rabbit_runtime.network import local_graph_environment
    before = set(os.listdir("/dev/shm"))
    env = local_graph_environment(dict(os.environ, ROS_DOMAIN_ID=str(domain)))
    p = subprocess.Popen([sys.executable, "-c", PROBE.format(endpoint=endpoint)], stdout=subprocess.PIPE,
                         text=True, env=env)
    try:
        assert p.stdout.readline().strip() == "up"
        deadline = time.monotonic() + 10.0
        new = set()
        while time.monotonic() < deadline and not new:
            new = {n for n in set(os.listdir("/dev/shm")) - before if is_new(n)}
            time.sleep(0.1)
        assert new, "the participant made no such shared-memory file (is the SHM transport on?)"
    except BaseException:
        p.kill()
        p.wait()
        raise
    return p, new


def test_a_killed_ros_process_leaves_no_segment_behind_once_cleaned(tmp_path):
    """For real: the probe is SIGKILLed; its segment stays in /dev/shm until it is cleaned, then it is gone."""
    p, new = _probe("n.create_publisher(Msg, 'shm_probe', 1)", 201, lambda n: n.endswith("_el") and "port" not in n)
    p.kill()
    p.wait()
    time.sleep(0.1)
    assert all(os.path.exists(f"/dev/shm/{n}") for n in new), "Fast DDS removed it itself: nothing to clean"
    remove_dead_shm_segments(min_age_s=0.0)
    assert not any(os.path.exists(f"/dev/shm/{n}") or os.path.exists(f"/dev/shm/{n[:-3]}") for n in new), new


# ---- ports (remove_dead_shm_ports) ------------------------------------------------------------------
def _port(d, number: int, size: int = 2048, *, lock: str = "_el", age_s: float = 10.0) -> str:
    (d / f"fastrtps_port{number}").write_bytes(b"\0" * size)
    (d / f"sem.fastrtps_port{number}_mutex").write_bytes(b"\0" * 32)
    lk = d / f"fastrtps_port{number}{lock}"
    lk.touch()
    t = time.time() - age_s
    os.utime(lk, (t, t))
    return str(lk)


def test_a_port_without_its_listener_goes_with_its_semaphore_a_listened_one_stays(tmp_path):
    from rabbit_runtime.network import remove_dead_shm_ports
    _port(tmp_path, 7411)                                      # its listener is gone
    _port(tmp_path, 7413, lock="_sl")                          # the shared-lock form, gone too
    live = _port(tmp_path, 7415)
    _port(tmp_path, 7417, age_s=0.0)                           # a listener just starting elsewhere
    (tmp_path / "fastrtps_port7419").write_bytes(b"x")         # no lock file: nothing says it is unused
    _segment(tmp_path, "0123456789abcdef")                     # a segment: remove_dead_shm_segments's, not this
    holder = subprocess.Popen([sys.executable, "-c", HOLD, live], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        out = remove_dead_shm_ports(str(tmp_path))
        assert out == {"removed": 2, "bytes": 2 * (2048 + 32), "in_use": 1}, out
        left = {p.name for p in tmp_path.iterdir()}
        for n in (7411, 7413):
            assert not {f"fastrtps_port{n}", f"sem.fastrtps_port{n}_mutex", f"fastrtps_port{n}_el",
                        f"fastrtps_port{n}_sl"} & left, left
        assert {"fastrtps_port7415", "sem.fastrtps_port7415_mutex", "fastrtps_port7415_el", "fastrtps_port7417",
                "fastrtps_port7417_el", "fastrtps_port7419", "fastrtps_0123456789abcdef",
                "fastrtps_0123456789abcdef_el"} <= left, left
        holder.kill()
        holder.wait()
        assert remove_dead_shm_ports(str(tmp_path))["removed"] == 1 and not os.path.exists(live)
    finally:
        holder.kill()
    assert remove_dead_shm_ports(str(tmp_path / "absent")) == {"removed": 0, "bytes": 0, "in_use": 0}


def test_a_killed_ros_process_leaves_no_port_behind_once_cleaned():
    """For real: the ports a SIGKILLed rclpy process listened on (in a domain of its own) stay in /dev/shm
    until cleaned, then they are gone with their semaphores; the ports of live processes are still there."""
    from rabbit_runtime.network import remove_dead_shm_ports
    p, new = _probe("n.create_subscription(Msg, 'shm_probe', lambda m: None, 1)", 203,
                    lambda n: n.startswith("fastrtps_port") and n[-3:] in ("_el", "_sl"))
    try:
        time.sleep(2.2)   # older than the age guard: the default guard, so no other run's starting port is touched
        in_use = remove_dead_shm_ports()["in_use"]
        assert in_use >= len(new) and all(os.path.exists(f"/dev/shm/{n}") for n in new)   # listened: kept
    finally:
        p.kill()
        p.wait()
    time.sleep(0.1)
    assert all(os.path.exists(f"/dev/shm/{n}") for n in new), "Fast DDS removed them itself: nothing to clean"
    remove_dead_shm_ports()
    gone = [n[:-3] for n in new]
    assert not any(os.path.exists(f"/dev/shm/{n}") or os.path.exists(f"/dev/shm/sem.{n}_mutex") for n in gone), gone
