"""QoS per topic class (docs/CONVENTIONS.md, "QoS").

- control path (per-cycle topics): lockstep = reliable, keep last 2000 (a slow reader --
  the recorder -- catches up without loss when the machine starves it for seconds); real
  time = best effort, depth 1 (a late sample is worthless; a reader that fell behind acts on
  the newest sample);
- control path, the control nodes' and the bridge's own readers in lockstep: best effort,
  keep last 2000, while the publishers stay reliable (so a reliable reader -- the recorder, the
  walk monitor, ``ros2 bag`` -- still matches and loses nothing). On one host the loop cannot
  outrun these readers: the bridge holds sample k + 1 until command k is in, so a message or two
  is in flight to each, far inside Fast DDS's shared-memory port (8192 messages,
  config/fastdds_loopback.xml) and their history (2000). What a reliable reader costs is paid at
  every message: its writer restarts a timer, which wakes Fast DDS's event thread, and the reader
  acknowledges (docs/PERFORMANCE.md, "Best effort readers in lockstep"). A reader whose process is
  stopped longer than Fast DDS's shared-memory health check (1 s) can lose what its port held;
  the bridge re-publishes the waiting sample every ``republish_period_s`` and each node re-sends
  its answer to a re-published input, and a node stopped 2-3 s took the loop up again
  (tests/test_lockstep_readers.py). Were a sample lost for good the loop would wait and end as
  stalled: a lockstep run can stop, never give other numbers. The walk monitor stays reliable:
  nothing re-sends an observer's sample, and stopped 5 s on best effort it lost some. Across hosts
  (UDP, where a datagram can be lost) the nodes' readers stay reliable too:
  ``lockstep_readers_reliable``;
- latched (status, gait command, start signal, recorder ready): reliable, transient
  local, depth 1 -- the last value reaches a late subscriber;
- commands (walk, push): reliable, depth 10, volatile;
- diagnostics: reliable, depth 10.
"""
from __future__ import annotations

import os
from typing import Mapping, Optional

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

LOCKSTEP_DEPTH = 2000


def control_qos(lockstep: bool = True, depth: Optional[int] = None) -> QoSProfile:
    """The 667 Hz path (see the module's text)."""
    if depth is None:
        depth = LOCKSTEP_DEPTH if lockstep else 1
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if lockstep else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)


def lockstep_readers_reliable(choice: str = "auto", env: Optional[Mapping[str, str]] = None) -> bool:
    """Whether the graph's own lockstep readers subscribe reliably (the module's text).

    ``choice`` (the nodes' ``lockstep_readers`` parameter): ``reliable`` / ``best_effort`` as said;
    ``auto`` = best effort when the project's one-host profile is in force (``env``'s
    FASTRTPS_DEFAULT_PROFILES_FILE is config/fastdds_loopback.xml: shared memory, loopback UDP), else
    reliable (``RABBIT_DDS_PROFILE=off`` or a profile of one's own: the graph may span hosts)."""
    from rabbit_runtime.common import LOCKSTEP_READERS
    if choice not in LOCKSTEP_READERS:
        raise ValueError(f"lockstep_readers must be one of {LOCKSTEP_READERS}, got {choice!r}")
    if choice != "auto":
        return choice == "reliable"
    from rabbit_runtime.network import is_loopback_profile
    return not is_loopback_profile((os.environ if env is None else env).get("FASTRTPS_DEFAULT_PROFILES_FILE"))


def control_reader_qos(lockstep: bool = True, reliable: bool = True) -> QoSProfile:
    """A graph reader of the 667 Hz path: ``control_qos``, but best effort in lockstep unless ``reliable``
    (``lockstep_readers_reliable``). Real time: ``control_qos(lockstep=False)`` either way."""
    qos = control_qos(lockstep=lockstep)
    if lockstep and not reliable:
        qos.reliability = ReliabilityPolicy.BEST_EFFORT
    return qos


def latched_qos() -> QoSProfile:
    """Status and configuration topics: the last value reaches a late subscriber."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def command_qos() -> QoSProfile:
    """Commands to the graph (walk start/stop, pushes): reliable, a short queue."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def diagnostics_qos() -> QoSProfile:
    return command_qos()
