"""Starting the graph's executables the way `ros2 run` does, and ending every one of them.

Each executable is resolved with ros2cli's rule (``<ament prefix>/lib/<pkg>/<exe>``) and
started in its own session (process group), with its output in a log file of the run
directory. ``ProcessGroup`` is a context manager: on success, failure, an exception or
Ctrl-C every process is sent SIGTERM, then SIGKILL after a grace period -- no orphans.
"""
from __future__ import annotations

import os
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence

from rabbit_description.errors import RabbitError
from rabbit_runtime.network import remove_dead_shm_ports, remove_dead_shm_segments
from rabbit_runtime.settings import format_value


class LaunchError(RabbitError):
    """An executable of the graph cannot be found, or died."""


def resolve_executable(package: str, executable: str) -> str:
    """The path `ros2 run <package> <executable>` would execute."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    try:
        prefix = get_package_prefix(package)
    except (PackageNotFoundError, OSError) as exc:
        raise LaunchError(f"package '{package}' not found in the ament index ({exc}); build and source env.sh") from None
    path = os.path.join(prefix, "lib", package, executable)
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        raise LaunchError(f"executable '{executable}' of package '{package}' not found at {path}")
    return path


def ros_args(node_name: Optional[str] = None, params: Optional[Dict[str, object]] = None,
             remaps: Optional[Dict[str, str]] = None, log_level: Optional[str] = None,
             params_file: Optional[os.PathLike] = None, namespace: Optional[str] = None) -> List[str]:
    """``--ros-args -r __node:=... [-r __ns:=NS] --params-file F -p k:=v ...`` for a node command line
    (``namespace`` None or "/": the default namespace, no ``__ns`` rule)."""
    out = ["--ros-args"]
    if node_name:
        out += ["-r", f"__node:={node_name}"]
    if namespace and namespace != "/":
        out += ["-r", f"__ns:={namespace}"]
    if params_file is not None:
        out += ["--params-file", str(params_file)]
    for k, v in (remaps or {}).items():
        out += ["-r", f"{k}:={v}"]
    for k, v in (params or {}).items():
        out += ["-p", f"{k}:={param_text(v)}"]
    if log_level:
        out += ["--log-level", log_level]
    return out


def param_text(v: object) -> str:
    """A parameter value as `-p name:=VALUE` wants it (YAML: true/false, lists in brackets)."""
    return format_value(v)


@dataclass
class Managed:
    name: str
    argv: List[str]
    proc: subprocess.Popen
    log_path: Path
    grace_s: float = 3.0   # SIGTERM -> SIGKILL


@dataclass
class ProcessGroup:
    log_dir: Path
    env: Dict[str, str] = field(default_factory=lambda: dict(os.environ))
    grace_s: float = 3.0
    procs: List[Managed] = field(default_factory=list)
    _shm_cleaned_upto: int = field(default=0, repr=False)   # processes stopped when /dev/shm was last cleaned

    def start(self, name: str, package: str, executable: str, args: Sequence[str] = (), *,
              grace_s: Optional[float] = None) -> Managed:
        return self.start_argv(name, [resolve_executable(package, executable), *args], grace_s=grace_s)

    def start_argv(self, name: str, argv: Sequence[str], *, grace_s: Optional[float] = None) -> Managed:
        """Start ``argv`` as it is (no ament resolution), managed like the graph's executables."""
        self.log_dir.mkdir(parents=True, exist_ok=True)
        log_path = self.log_dir / f"{name}.log"
        log = open(log_path, "wb")
        argv = list(argv)
        proc = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                env=self.env, start_new_session=True)
        log.close()
        m = Managed(name, argv, proc, log_path, grace_s if grace_s is not None else self.grace_s)
        self.procs.append(m)
        return m

    def check_alive(self) -> None:
        """Raise LaunchError naming the first process that has exited, with its log's tail."""
        for m in self.procs:
            rc = m.proc.poll()
            if rc is not None:
                raise LaunchError(f"process '{m.name}' exited with status {rc}; last lines of {m.log_path}:\n"
                                  + tail(m.log_path))

    def stop(self, first: Sequence[str] = ()) -> Dict[str, Optional[int]]:
        """SIGTERM every process group, then SIGKILL what is left after the grace period.

        Processes named in ``first`` are stopped (and waited for) before the others: the
        bridge first, so the loop halts and the rest can drain what is in flight.
        """
        if self.stop_now(first):
            time.sleep(0.5)
        for m in self.procs:
            if m.proc.poll() is None:
                _signal_group(m.proc, signal.SIGTERM)
        t0 = time.monotonic()
        for m in self.procs:
            while m.proc.poll() is None and time.monotonic() < t0 + m.grace_s:
                time.sleep(0.02)
        for m in self.procs:
            if m.proc.poll() is None:
                _signal_group(m.proc, signal.SIGKILL)
                m.proc.wait(timeout=5)
            else:  # the leader exited; make sure nothing it started lingers
                _signal_group(m.proc, signal.SIGKILL)
        # what a killed process's Fast DDS participant left in /dev/shm (rabbit_runtime.network); once per set of
        # processes: a walk stops its group, then the group's __exit__ stops it again
        if len(self.procs) > self._shm_cleaned_upto:
            remove_dead_shm_segments()
            remove_dead_shm_ports()
            self._shm_cleaned_upto = len(self.procs)
        return {m.name: m.proc.returncode for m in self.procs}

    def stop_now(self, names: Sequence[str]) -> List[str]:
        """SIGTERM the named processes still running and wait for each to exit (SIGKILL if it has not
        within the group's grace period); the names of those signalled. The others run on."""
        early = [m for m in self.procs if m.name in names and m.proc.poll() is None]
        for m in early:
            _signal_group(m.proc, signal.SIGTERM)
        for m in early:
            try:
                m.proc.wait(timeout=self.grace_s)
            except subprocess.TimeoutExpired:
                _signal_group(m.proc, signal.SIGKILL)
        return [m.name for m in early]

    def __enter__(self) -> "ProcessGroup":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def _signal_group(proc: subprocess.Popen, sig: int) -> None:
    try:
        os.killpg(proc.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def cpu_ns(pid: int) -> Optional[int]:
    """User + system time of every thread of a process [ns], None if it is gone (Linux /proc): the on-CPU
    time of each thread (/proc/PID/task/*/schedstat, ns), or, on a kernel without schedstats, the
    process's clock ticks (/proc/PID/stat fields 14 + 15). A thread that has ended is no longer in the
    first sum: the graph's processes keep theirs for their lifetime."""
    total = 0
    try:
        tasks = os.listdir(f"/proc/{pid}/task")
    except OSError:
        return None
    for task in tasks:
        try:
            with open(f"/proc/{pid}/task/{task}/schedstat") as f:
                total += int(f.read().split()[0])
        except (OSError, ValueError, IndexError):
            pass   # a thread that just ended
    if total > 0:
        return total
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) * 1_000_000_000 // os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


def group_cpu_seconds(group: "ProcessGroup", own: str) -> Dict[str, float]:
    """The CPU time (``cpu_ns``) of each running process of ``group`` by its name, and of this process under
    the label ``own`` (time.process_time: user + system of all its threads, to the nanosecond; os.times,
    used before, counts 10 ms clock ticks, and a --quick bench's 12 ms of its own over a lockstep run
    once read as 0) [s]. A process that has exited is left out."""
    out = {}
    for m in group.procs:
        ns = cpu_ns(m.proc.pid) if m.proc.poll() is None else None
        if ns is not None:
            out[m.name] = ns * 1e-9
    out[own] = time.process_time()
    return out


def cpu_us_per_cycle(start: Dict[str, float], end: Dict[str, float], cycles: int) -> Dict[str, float]:
    """CPU per cycle [us] of each process in both snapshots of ``group_cpu_seconds``, over ``cycles``
    ({} when no cycle passed)."""
    if cycles <= 0:
        return {}
    return {name: (end[name] - start[name]) / cycles * 1e6 for name in end if name in start}


def tail(path: Path, lines: int = 15) -> str:
    try:
        return "\n".join(Path(path).read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return "(no log)"
