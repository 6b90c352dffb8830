"""ProcessGroup.stop cleans /dev/shm of what its dead processes left once per set of processes: a walk stops
its group and the group's __exit__ stops it again; a process started after a stop gets its own cleanup."""
import sys

from rabbit_control.graph import processes
from rabbit_control.graph.processes import ProcessGroup


def test_stop_cleans_shared_memory_once_per_set_of_processes(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(processes, "remove_dead_shm_segments", lambda: calls.append("segments"))
    monkeypatch.setattr(processes, "remove_dead_shm_ports", lambda: calls.append("ports"))
    sleeper = [sys.executable, "-c", "import time; time.sleep(30)"]
    with ProcessGroup(tmp_path) as group:
        group.start_argv("a", sleeper, grace_s=0.2)
        codes = group.stop()
        assert codes["a"] is not None and calls == ["segments", "ports"]
        group.stop()                                   # again: nothing new stopped, nothing to clean
        assert calls == ["segments", "ports"]
        group.start_argv("b", sleeper, grace_s=0.2)
    assert calls == ["segments", "ports"] * 2           # __exit__ stopped "b": cleaned for it
