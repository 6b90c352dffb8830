"""QoS per topic class (docs/CONVENTIONS.md, "QoS").

- control path (per-cycle topics): lockstep = reliable, keep last 2000 (a slow reader --
  the walk monitor, the recorder -- catches up without loss when the machine starves it
  for seconds); real time = best effort, depth 1 (a late sample is worthless; a reader
  that fell behind acts on the newest sample);
- latched (status, gait command, start signal, recorder ready): reliable, transient
  local, depth 1 -- the last value reaches a late subscriber;
- commands (walk, push): reliable, depth 10, volatile;
- diagnostics: reliable, depth 10.
"""
from __future__ import annotations

from typing import Optional

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

LOCKSTEP_DEPTH = 2000


def control_qos(lockstep: bool = True, depth: Optional[int] = None) -> QoSProfile:
    """The 667 Hz path (see the module's text)."""
    if depth is None:
        depth = LOCKSTEP_DEPTH if lockstep else 1
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if lockstep else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)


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
