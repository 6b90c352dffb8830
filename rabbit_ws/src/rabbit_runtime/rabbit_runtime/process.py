"""Hot-path hygiene for a process of the 667 Hz path (rclpy-free)."""
from __future__ import annotations

from typing import Dict, Sequence


def tune_process(*, cpu_affinity: Sequence[int] = (), realtime_priority: int = 0, freeze_gc: bool = True) -> Dict[str, str]:
    """Hot-path hygiene for a process of the 667 Hz path, applied once after start-up.

    ``freeze_gc``: a full collection, then ``gc.freeze()``: every object built during
    start-up (nodes, models, gait tables) moves to the permanent generation, so the
    collections the cycle's small allocations still trigger only look at young objects.
    ``cpu_affinity``: pin the process to these CPUs (empty = leave it). ``realtime_priority``
    (1..99): SCHED_FIFO at that priority (0 = leave the normal scheduler). The OS may refuse
    either (no CAP_SYS_NICE, a container's CPU set): the process then carries on as it is,
    and the returned outcome -- one line per setting, also fit for a log -- says so.
    """
    import gc
    import os
    outcome: Dict[str, str] = {}
    # Linux applies both per thread: every thread of the process (the middleware's receive and
    # event threads too, created before this call) gets them.
    try:
        threads = [int(t) for t in os.listdir("/proc/self/task")]
    except OSError:
        threads = [0]
    if cpu_affinity:
        try:
            for tid in threads:
                os.sched_setaffinity(tid, set(int(c) for c in cpu_affinity))
            outcome["cpu_affinity"] = (f"{len(threads)} threads pinned to CPUs "
                                       + ",".join(str(c) for c in sorted(os.sched_getaffinity(0))))
        except (OSError, ValueError, AttributeError) as exc:
            outcome["cpu_affinity"] = f"not applied ({exc}); running on every CPU"
    if realtime_priority > 0:
        try:
            for tid in threads:
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(int(realtime_priority)))
            outcome["realtime_priority"] = f"{len(threads)} threads SCHED_FIFO priority {int(realtime_priority)}"
        except (OSError, ValueError, AttributeError) as exc:
            outcome["realtime_priority"] = f"not applied ({exc}); normal scheduling"
    if freeze_gc:
        gc.collect()
        gc.freeze()
        outcome["gc"] = f"frozen after start-up ({gc.get_freeze_count()} objects)"
    return outcome
