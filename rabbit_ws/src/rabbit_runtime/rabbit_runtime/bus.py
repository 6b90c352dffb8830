"""In-process delivery between nodes composed in one process (rclpy-free)."""
from __future__ import annotations

from typing import Any, Callable, Dict, Iterable


class LocalBus:
    """In-process delivery of the control path's topics between nodes composed in one process.

    rclpy has no intra-process transport: between two nodes of one process every message is
    serialised, handed to the middleware, deserialised into a new Python object and
    dispatched by the executor. The container took 1450-1730 us of CPU per lockstep cycle with these
    hops through the middleware, 870-990 us with the bus (docs/PERFORMANCE.md,
    "What was changed for the hot path, and what each change measured", item 1).
    With a bus, a node's subscription to one of ``topics`` is a direct call from the
    publishing node of the same process, with the published object. The middleware
    publication still happens, for every other subscriber (other processes, the recorder,
    monitors) -- but only when one is matched, and after the callback that received the
    cycle's input from the middleware has returned (the motor command, a plain publisher,
    is out by then: observers' copies are off the control path). The cycle joins make the
    result independent of delivery order, so the messages are those of the middleware path.
    A subscriber must not modify a message it receives, nor keep it past its cycle (the
    publisher reuses it).

    ``topics`` are the names as the nodes spell them (relative ones included); a node delivers
    and subscribes under a topic's resolved name (``RabbitNode.bus_topic``: its namespace and
    remapping applied), so a remapped node meets only the nodes whose topic it shares.
    """

    def __init__(self, topics: Iterable[str]):
        self.topics = frozenset(topics)
        self._callbacks: Dict[str, list] = {}
        self._depth = 0
        self._deferred: list = []

    def subscribe(self, topic: str, callback: Callable[[Any], None]) -> None:
        self._callbacks.setdefault(topic, []).append(callback)

    def publisher(self, topic: str, middleware_publisher) -> "LocalPublisher":
        return LocalPublisher(self, middleware_publisher, self._callbacks.setdefault(topic, []))

    def entry(self, callback: Callable[[Any], None]) -> Callable[[Any], None]:
        """Wrap a middleware callback of a node on the bus: the bus's middleware publications
        made while it runs go out when it returns."""
        def run(msg) -> None:
            self._depth += 1
            try:
                callback(msg)
            finally:
                self._depth -= 1
                if self._depth == 0:
                    self.flush()
        return run

    def flush(self) -> None:
        deferred, self._deferred = self._deferred, []
        for pub, msg in deferred:
            pub.publish(msg)


class LocalPublisher:
    """A publisher on a LocalBus topic: the in-process subscribers first, then -- deferred to the
    end of the middleware callback being served, and only when a subscriber is matched there
    (publishing to nobody still costs a serialisation and a history entry) -- the middleware."""

    def __init__(self, bus: LocalBus, publisher, callbacks: list):
        self.bus = bus
        self.publisher = publisher
        self.callbacks = callbacks   # the bus's list: subscribers created later are included

    def publish(self, msg) -> None:
        bus = self.bus
        bus._depth += 1
        try:
            for cb in self.callbacks:
                cb(msg)
        finally:
            bus._depth -= 1
        if self.publisher.get_subscription_count():
            bus._deferred.append((self.publisher, msg))
        if bus._depth == 0:
            bus.flush()
