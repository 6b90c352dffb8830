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
