"""Graph-level test helpers: an isolated ROS domain per test, and process hygiene."""

import pytest

from rabbit_control.graph.domain import allocate_domain_id
from rabbit_runtime.network import local_graph_environment


@pytest.fixture
def ros_domain(monkeypatch):
    """A ROS_DOMAIN_ID no other test or run on this machine is using, localhost-only discovery."""
    with allocate_domain_id() as domain:
        monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
        for k, v in local_graph_environment().items():
            if k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE"):
                monkeypatch.setenv(k, v)
        yield domain


import sys as _sys
from pathlib import Path as _Path

_sys.path.insert(0, str(_Path(__file__).resolve().parent))  # tests/walking.py, shared by the graph tests
