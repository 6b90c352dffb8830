"""Per-node diagnostics: counted rejections, the last error, a DiagnosticArray now and then."""
from __future__ import annotations

import time
from typing import Any, Dict, Optional

from rabbit_runtime import topics
from rabbit_runtime.qos import diagnostics_qos


class Diagnostics:
    """Counts rejected inputs and publishes a diagnostic_msgs/DiagnosticArray every ``every`` cycles.

    Driven by the node's own cycle callbacks (no timer), so lockstep runs stay deterministic.
    """

    def __init__(self, node, every: int = 667):
        from diagnostic_msgs.msg import DiagnosticArray
        self.node = node
        self.every = every
        self.counters: Dict[str, int] = {}
        self.last_error = ""
        self.level = 0
        self._logged_at: Dict[str, float] = {}   # key -> when its last line was logged [s, monotonic]
        self._held: Dict[str, int] = {}          # key -> lines held back since
        self.pub = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, diagnostics_qos())

    def count(self, key: str, n: int = 1) -> None:
        self.counters[key] = self.counters.get(key, 0) + n

    def error(self, key: str, message: str, *, throttle_s: float = 1.0, now_s: Optional[float] = None) -> None:
        """A rejected input: counted, kept as last_error, logged -- at most once per ``throttle_s``
        [s, monotonic; ``now_s`` to pass the time in] per ``key``; the next line logged says how many
        were held back.

        Throttled here, not by rclpy's ``throttle_duration_sec``: rclpy finds its caller (``inspect``,
        ``realpath``) on every call before its throttle decides, 0.3-1 ms on this VM -- measured as
        a quarter of a real-time driver's CPU while it rejected samples -- and it refuses a call site
        whose throttle changes (``sensor_faults`` logs unthrottled, the rest at 1 s).
        """
        self.count(key)
        self.last_error = message
        self.level = max(self.level, 1)
        now = time.monotonic() if now_s is None else now_s
        last = self._logged_at.get(key)
        if throttle_s > 0.0 and last is not None and now - last < throttle_s:
            self._held[key] = self._held.get(key, 0) + 1
            return
        self._logged_at[key] = now
        held = self._held.pop(key, 0)
        self.node.get_logger().warning(message if not held else f"{message} ({held} more of {key} not logged "
                                                                 f"since the previous line)")

    def due(self, cycle: int) -> bool:
        """This cycle publishes (``tick``): callers build the ``extra`` values only then."""
        return not cycle % self.every

    def tick(self, cycle: int, stamp=None, extra: Optional[Dict[str, Any]] = None) -> None:
        if cycle % self.every:
            return
        self.publish(stamp, extra)

    def publish(self, stamp=None, extra: Optional[Dict[str, Any]] = None) -> None:
        """``stamp``: a builtin_interfaces/Time, or (sec, nanosec) as a codec record carries it."""
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
        arr = DiagnosticArray()
        if isinstance(stamp, tuple):
            arr.header.stamp.sec, arr.header.stamp.nanosec = int(stamp[0]), int(stamp[1])
        elif stamp is not None:
            arr.header.stamp = stamp
        st = DiagnosticStatus(level=bytes([self.level]), name=self.node.get_fully_qualified_name(),
                              hardware_id="rabbit", message=self.last_error or "ok")
        items = dict(self.counters)
        if extra:
            items.update(extra)
        st.values = [KeyValue(key=k, value=str(v)) for k, v in sorted(items.items())]
        arr.status = [st]
        self.pub.publish(arr)
