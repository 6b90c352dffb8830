"""Graph-level test helpers: an isolated ROS domain per test, and process hygiene."""
import os

import pytest

from rabbit_control.graph.domain import allocate_domain_id


@pytest.fixture
def ros_domain(monkeypatch):
    """A ROS_DOMAIN_ID no other test or run on this machine is using, localhost-only discovery."""
    with allocate_domain_id() as domain:
        monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
        monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        yield domain


import sys as _sys
from pathlib import Path as _Path

_sys.path.insert(0, str(_Path(__file__).resolve().parent))  # tests/walking.py, shared by the graph tests
