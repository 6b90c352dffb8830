"""The cycle join that makes lockstep deterministic (rclpy-free)."""
from __future__ import annotations

from typing import Any, Callable, Dict, Mapping, Optional, Sequence


class CycleJoin:
    """Collects the messages of one sensor cycle from several topics; fires when all are in.

    Deterministic in lockstep: a node acts on cycle k only when every input of cycle k
    is present, whatever the order DDS delivers them in. Older incomplete cycles are
    dropped (counted) when a newer one completes -- in real time a lost sample must not
    stall the loop. At most ``keep`` incomplete cycles are held; beyond that the oldest
    goes (counted). A message for a cycle already fired (a duplicate, or one behind) is
    ignored.
    """

    def __init__(self, topics: Sequence[str], callback: Callable[[int, Dict[str, Any]], None], *, keep: int = 8):
        self.topics = tuple(topics)
        self.callback = callback
        self.keep = keep
        self.pending: Dict[int, Dict[str, Any]] = {}
        self.last_fired = -1
        self.dropped = 0

    def add(self, topic: str, cycle: int, msg: Any) -> None:
        if cycle <= self.last_fired:
            return
        slot = self.pending.setdefault(cycle, {})
        slot[topic] = msg
        if len(slot) == len(self.topics):
            del self.pending[cycle]
            for c in [c for c in self.pending if c < cycle]:
                del self.pending[c]
                self.dropped += 1
            self.last_fired = cycle
            self.callback(cycle, slot)
        elif len(self.pending) > self.keep:
            oldest = min(self.pending)
            del self.pending[oldest]
            self.dropped += 1

    def waiting(self, names: Optional[Mapping[str, str]] = None) -> Optional[str]:
        """None when nothing is pending; else which inputs the oldest incomplete cycle waits for
        (``names`` maps the join's topic keys to the topics' names, for the message)."""
        if not self.pending:
            return None
        names = names or {}
        oldest = min(self.pending)
        have = sorted(self.pending[oldest])
        missing = [t for t in self.topics if t not in self.pending[oldest]]
        label = lambda keys: ", ".join(names.get(k, k) for k in keys)  # noqa: E731
        return (f"cycle {oldest} has {label(have)} but waits for {label(missing)} "
                f"({len(self.pending)} incomplete cycles up to {max(self.pending)}; last joined {self.last_fired}; "
                f"{self.dropped} dropped)")
