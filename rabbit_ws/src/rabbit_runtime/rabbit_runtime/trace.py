"""Where a cycle's time goes: per-message timestamps of the control path (off unless asked for).

    RABBIT_TRACE_DIR=out/trace rabbit walk --mode realtime --duration 20 ...
    python tools/rt_trace.py out/trace        # hops, per-node times, slow cycles, plant overruns

With ``RABBIT_TRACE_DIR`` set in its environment, every process of the graph keeps one event per
control-path message it takes or publishes -- (monotonic time [ns], topic, kind, stamp [ns]) -- and
writes them to ``<dir>/<executable>-<pid>.json`` when it exits. The monotonic clock is one clock for
every process of the machine, and the stamp names the sensor cycle, so the events of one cycle line
up across processes: the bridge publishes the sample, the driver takes it, publishes its joint
states, the estimator takes those, and so on back to the bridge's command.

Kinds: ``TAKEN`` (a raw subscription's callback was entered, before decoding), ``PUBLISHING`` (the
publish call began: a receiver on the other CPU may take the message before the call returns, so a
hop counts from here and includes the publish), ``PLANT_START`` / ``PLANT_END`` (the bridge's
plant step) with stamp -1. Apart, in ``GC_EVENTS`` (the file's ``gc``): ``GC_START`` / ``GC_END`` of
every collection of Python's garbage collector in the process, with the generation as the stamp.

Off (the default) nothing of this is on the path: the traced wrappers (rabbit_runtime.lean) are
chosen when a subscription or a publisher is made. On, an event is a tuple appended to a list:
about a microsecond.
rclpy-free.
"""
from __future__ import annotations

import atexit
import json
import os
import sys
import time
from pathlib import Path
from typing import List, Optional, Tuple

TAKEN, PUBLISHING, PLANT_START, PLANT_END, GC_START, GC_END = range(6)

DIR: Optional[str] = os.environ.get("RABBIT_TRACE_DIR") or None
ON: bool = DIR is not None
EVENTS: List[Tuple[int, str, int, int]] = []
GC_EVENTS: List[Tuple[int, str, int, int]] = []
now_ns = time.monotonic_ns


def event(topic: str, kind: int, stamp_ns: int, t_ns: Optional[int] = None) -> None:
    """Keep one event (``t_ns``: when, monotonic [ns]; default now). Callers test ``ON`` first."""
    EVENTS.append((now_ns() if t_ns is None else t_ns, topic, kind, stamp_ns))


def spanned(fn, label: str, start_kind: int, end_kind: int):
    """``fn`` with an event of ``start_kind`` before each call and one of ``end_kind`` after it (stamp -1)."""
    def traced(*args, **kwargs):
        EVENTS.append((now_ns(), label, start_kind, -1))
        try:
            return fn(*args, **kwargs)
        finally:
            EVENTS.append((now_ns(), label, end_kind, -1))
    return traced


def _process_name() -> str:
    argv0 = sys.argv[0] if sys.argv and sys.argv[0] else "python"
    return Path(argv0).name.replace(".py", "") or "python"


def dump(directory: Optional[str] = None) -> Optional[Path]:
    """Write the events to ``<directory>/<executable>-<pid>.json`` (``{"process", "pid", "argv",
    "events": [[t_ns, topic, kind, stamp_ns], ...], "gc": [...]}``); returns the path (None when off)."""
    directory = directory or DIR
    if directory is None:
        return None
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{_process_name()}-{os.getpid()}.json"
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps({"process": _process_name(), "pid": os.getpid(), "argv": list(sys.argv),
                               "events": EVENTS, "gc": GC_EVENTS}))
    tmp.replace(path)
    return path


def _on_gc(phase: str, info: dict) -> None:
    GC_EVENTS.append((now_ns(), "gc", GC_START if phase == "start" else GC_END, int(info.get("generation", -1))))


if ON:
    import gc
    gc.callbacks.append(_on_gc)
    atexit.register(dump)
