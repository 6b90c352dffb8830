"""Who can reach the graph: DDS confined to this machine unless asked (rclpy-free).

With `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` alone, Fast DDS keeps discovery on this
machine but its sockets still bind 0.0.0.0 and the external interface (measured with
`ss -uapn`), so anyone on the network can send to them. RABBIT's default Fast DDS
profile (``config/fastdds_loopback.xml``: shared memory + UDPv4 with the interface
allow-list 127.0.0.1, no built-in transports) binds loopback only. With that profile in
force the discovery range is left to the profile (SYSTEM_DEFAULT: rmw_fastrtps's
LOCALHOST mode would add sockets on every interface again). To run the graph across
machines set ``RABBIT_DDS_PROFILE=off`` (or your own FASTRTPS_DEFAULT_PROFILES_FILE):
README, "Network". None of this authenticates anyone: that is SROS2's (README).
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Mapping, Optional

PROFILE_NAME = "fastdds_loopback.xml"


def loopback_profile() -> Optional[Path]:
    """The installed profile (share/rabbit_runtime/config), or the source tree's; None if absent."""
    try:
        from ament_index_python.packages import get_package_share_directory
        p = Path(get_package_share_directory("rabbit_runtime")) / "config" / PROFILE_NAME
        if p.is_file():
            return p
    except Exception:  # noqa: BLE001 - no ament index (a bare checkout): try the source tree
        pass
    p = Path(__file__).resolve().parents[1] / "config" / PROFILE_NAME
    return p if p.is_file() else None


def local_graph_environment(env: Optional[Mapping[str, str]] = None) -> dict:
    """``env`` (default: os.environ) for a graph confined to this machine.

    Unless ``RABBIT_DDS_PROFILE=off`` or FASTRTPS_DEFAULT_PROFILES_FILE is already set, the
    loopback profile is put in force; with it the discovery range is SYSTEM_DEFAULT (the
    profile confines), without it LOCALHOST (discovery only) unless set.
    """
    out = dict(os.environ if env is None else env)
    if out.get("RABBIT_DDS_PROFILE", "on") != "off" and not out.get("FASTRTPS_DEFAULT_PROFILES_FILE"):
        profile = loopback_profile()
        if profile is not None:
            out["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
    if is_loopback_profile(out.get("FASTRTPS_DEFAULT_PROFILES_FILE")):
        out["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"
    else:
        out.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    return out


def is_loopback_profile(path: Optional[str]) -> bool:
    return bool(path) and Path(path).name == PROFILE_NAME


# ---- shared memory left by processes that are gone ----------------------------------------------------
# Fast DDS gives each participant a shared-memory segment, /dev/shm/fastrtps_<16 hex>, 4 MB with this
# profile's segment_size, and a lock file beside it (<name>_el) that the owner holds locked (flock) for as
# long as it lives. A process that ends without destroying its participant -- SIGKILL, os._exit (the
# floor's relays skip rclpy's teardown: DESIGN section 7), a crash -- leaves both behind, and nothing
# removes them: 1.7 GB of them had gathered in /dev/shm on 22 Dec (`fastdds shm clean` freed it), about
# 65 segments per `make test`. The lock is released by the kernel when its holder dies, so a segment whose
# lock can be taken has no owner left. Ports (fastrtps_port<N>: the queue a participant listens on, its
# number from the domain and the participant's index) come with a lock file too (<port>_el, or _sl), held
# by the listening process, and a semaphore (sem.<port>_mutex); a port whose lock can be taken has no
# listener left, and goes with its lock and its semaphore (remove_dead_shm_ports, what `fastdds shm clean`
# does for ports). A port without a lock file is left alone: nothing tells whether it is in use.
_SEGMENT_PREFIXES = ("fastrtps_", "fastdds_")


def _is_segment_lock(name: str) -> bool:
    for prefix in _SEGMENT_PREFIXES:
        if name.startswith(prefix) and name.endswith("_el"):
            guid = name[len(prefix):-3]
            return len(guid) == 16 and all(c in "0123456789abcdef" for c in guid)
    return False


def remove_dead_shm_segments(shm_dir: str = "/dev/shm", *, min_age_s: float = 2.0) -> dict:
    """Remove the Fast DDS shared-memory segments whose owning process is gone (their lock file can be
    locked); segments of live processes, this one's included, are kept. A lock file younger than
    ``min_age_s`` is left alone: a participant starting in another process creates it an instant before it
    locks it. Returns ``{"removed": n, "bytes": b, "in_use": k}``. Never raises: a directory that cannot be
    read gives zeros."""
    return _remove_unlocked(shm_dir, min_age_s, _is_segment_lock, lambda lock: (lock[:-3],))


def _is_port_lock(name: str) -> bool:
    if not (name.startswith("fastrtps_port") and name[-3:] in ("_el", "_sl")):
        return False
    number = name[len("fastrtps_port"):-3]
    return 0 < len(number) <= 5 and number.isdigit()


def remove_dead_shm_ports(shm_dir: str = "/dev/shm", *, min_age_s: float = 2.0) -> dict:
    """Remove the Fast DDS shared-memory ports whose listening process is gone (their lock file can be
    locked): the port, its lock file and its semaphore (``sem.<port>_mutex``). Ports with a live
    listener, this process's included, are kept; a lock file younger than ``min_age_s`` is left alone (a
    listener starting elsewhere creates it an instant before it locks it). Returns ``{"removed": n,
    "bytes": b, "in_use": k}`` (ports, the bytes of their files). Never raises."""
    return _remove_unlocked(shm_dir, min_age_s, _is_port_lock, lambda lock: (lock[:-3], f"sem.{lock[:-3]}_mutex"))


def _remove_unlocked(shm_dir: str, min_age_s: float, is_lock, companions) -> dict:
    """For each file of ``shm_dir`` that ``is_lock`` names a lock, older than ``min_age_s``: if it can be
    locked (its holder is gone), remove ``companions(lock)`` and the lock itself, and count it removed
    (with the bytes of its files); else count it in use."""
    import fcntl
    import time
    out = {"removed": 0, "bytes": 0, "in_use": 0}
    now = time.time()
    try:
        names = os.listdir(shm_dir)
    except OSError:
        return out
    for name in names:
        if not is_lock(name):
            continue
        lock = os.path.join(shm_dir, name)
        try:
            if now - os.stat(lock).st_mtime < min_age_s:   # created then, not locked yet (zero length)
                continue
            fd = os.open(lock, os.O_RDONLY)
        except OSError:
            continue
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                out["in_use"] += 1
                continue
            for f in companions(name):
                path = os.path.join(shm_dir, f)
                try:
                    size = os.stat(path).st_size
                    os.remove(path)
                    out["bytes"] += size
                except OSError:
                    pass
            try:
                os.remove(lock)
                out["removed"] += 1
            except OSError:
                pass
        finally:
            os.close(fd)
    return out
