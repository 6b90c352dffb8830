"""Per-node diagnostics: counted rejections, the last error, a DiagnosticArray now and then."""
from __future__ import annotations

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
        self.pub = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, diagnostics_qos())

    def count(self, key: str, n: int = 1) -> None:
        self.counters[key] = self.counters.get(key, 0) + n

    def error(self, key: str, message: str, *, throttle_s: float = 1.0) -> None:
        """A rejected input: counted, kept as last_error, logged (throttled)."""
        self.count(key)
        self.last_error = message
        self.level = max(self.level, 1)
        self.node.get_logger().warning(message, throttle_duration_sec=throttle_s)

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
