"""The lean hot path (issue 11): control-path messages as raw CDR and plain records, no message objects.

A typed rclpy subscription deserialises every message into new Python objects (the message,
its Header, its Time, numpy arrays) before the callback, and a typed publish converts a
message object back; on this VM that is tens of microseconds per message, against cores of
15-45 us (docs/PERFORMANCE.md). Here a node shell subscribes with ``raw=True`` and decodes
with :mod:`rabbit_runtime.codec` into a namedtuple of plain fields (``header_stamp_sec``,
``cycle``, ``q`` ...), and publishes ``bytes`` encoded by the codec. The wire is unchanged:
the same types on the same topics, byte for byte what rclpy would send (tested field for
field in ``test/test_codec.py``, and end to end in ``tests/test_lean.py``).

- :class:`RecordPublisher` -- ``publish(record)``: encode, publish the bytes (``publish_bytes``
  for bytes already encoded). On a LocalBus topic it sits behind the bus's publisher, so
  in-process subscribers get the record itself and the middleware copy is encoded only when
  an observer is matched, after the cycle's command is out.
- :func:`decoding` -- wraps a record callback as a raw-subscription callback: a buffer the codec
  refuses is counted and reported on /diagnostics naming the topic, the byte offset and the
  cycle when it can be read (``rejected:<topic>``), and dropped; nothing reaches the node.
- :func:`as_record` -- a typed message (tests, tools calling a node's callback directly) as the
  record the raw path would have decoded from it.
- :class:`SampleClock` -- the node's ROS clock on sim time without a per-cycle /clock
  subscription (see there).
- :class:`RawTakes` -- raw subscriptions no executor serves, taken by their owner's own loop
  (the recorder's topics, the walk monitor's streams).

rclpy-free, like the codec (the publisher and the node are duck-typed).
"""
from __future__ import annotations

import struct
import time
from typing import Callable, Optional

from rabbit_runtime import topics, trace
from rabbit_runtime.codec import Codec, CodecError, codec_for, joint_state_codec

_CYCLE_AT = struct.Struct("<Q")
_STAMP_AT = struct.Struct("<iI")   # header.stamp (sec, nanosec) right after the 4-byte CDR header
_TRACING = trace.ON                # RABBIT_TRACE_DIR (rabbit_runtime.trace): one event per message


def codec_of(msg_type) -> Codec:
    """The shared codec of a message class; JointState with the graph's 7 names as its template."""
    if getattr(msg_type, "__name__", "") == "JointState" and "sensor_msgs" in getattr(msg_type, "__module__", ""):
        return joint_state_codec()
    return codec_for(msg_type)


def as_record(codec: Codec, msg) -> tuple:
    """``msg`` as a record of ``codec``: a record already is one; a message object is read field by field."""
    if type(msg) is codec.Record:
        return msg
    return codec.from_message(msg)


def cycle_hint(codec: Codec, data) -> Optional[int]:
    """The ``cycle`` field of a buffer the codec refused, when the type has one right after the Header
    with an empty frame_id (payload offset 16) and the buffer is long enough; else None."""
    names = codec.field_names
    if len(names) < 4 or names[3] != "cycle" or names[2] != "header_frame_id":
        return None
    try:
        if len(data) >= 28 and _CYCLE_AT.unpack_from(data, 12)[0] == 1:   # frame_id '' (length 1): cycle @16
            return _CYCLE_AT.unpack_from(data, 20)[0]
    except (TypeError, struct.error):
        return None
    return None


def decoding(codec: Codec, topic: str, callback: Callable[[tuple], None], diag) -> Callable[[bytes], None]:
    """A raw-subscription callback: decode, hand the record to ``callback``; a refused buffer is
    reported on ``diag`` (topic, what the codec says -- byte offset and field --, the cycle if readable)."""
    decode = codec.decode

    def on_raw(data) -> None:
        try:
            rec = decode(data)
        except CodecError as exc:
            c = cycle_hint(codec, data)
            where = f" (cycle {c})" if c is not None else ""
            diag.error(f"rejected:{topic}", f"{topic}{where}: undecodable {codec.short_name} "
                                            f"({len(data)} bytes): {exc}; dropped")
            return
        callback(rec)

    return _traced_take(topic, on_raw) if _TRACING and _stamped(codec) else on_raw


# ---- tracing (rabbit_runtime.trace, RABBIT_TRACE_DIR): wrappers chosen once, nothing on the path when off ----
def _stamped(codec: Codec) -> bool:
    """The type starts with a Header: its CDR carries the stamp right after the 4-byte header."""
    return tuple(codec.field_names[:2]) == ("header_stamp_sec", "header_stamp_nanosec")


def _stamp_ns(data) -> Optional[int]:
    try:
        sec, nsec = _STAMP_AT.unpack_from(data, 4)
    except (TypeError, struct.error):
        return None
    return sec * 1_000_000_000 + nsec


def _traced_take(topic: str, on_raw: Callable[[bytes], None]) -> Callable[[bytes], None]:
    """``on_raw`` with a TAKEN event (the time it was entered, the buffer's stamp) before it."""
    def traced(data) -> None:
        t0 = trace.now_ns()
        stamp = _stamp_ns(data)
        if stamp is not None:
            trace.event(topic, trace.TAKEN, stamp, t0)
        on_raw(data)
    return traced


def _traced_publish(publisher) -> Callable[[bytes], None]:
    """``publisher.publish`` with a PUBLISHING event (the time the call began, the bytes' stamp)."""
    pub, topic = publisher.publish, publisher.topic_name

    def traced(data) -> None:
        t0 = trace.now_ns()
        pub(data)
        stamp = _stamp_ns(data)
        if stamp is not None:
            trace.event(topic, trace.PUBLISHING, stamp, t0)
    return traced


class RecordPublisher:
    """A middleware publisher fed with codec records: ``publish(record)`` sends ``codec.encode(*record)``.

    Behaves like the rclpy publisher it wraps for everything else a shell or the LocalBus asks of
    it (``get_subscription_count``). ``publish`` also accepts a message object of the type (converted
    field by field: tools and tests), and ``publish_bytes`` sends bytes already encoded.
    """

    __slots__ = ("publisher", "codec", "_encode", "_pub", "_record", "published")

    def __init__(self, publisher, codec: Codec):
        self.publisher = publisher
        self.codec = codec
        self._encode = codec.encode
        self._pub = _traced_publish(publisher) if _TRACING and _stamped(codec) else publisher.publish
        self._record = codec.Record
        self.published = 0   # messages handed to the middleware (a recording's reference: what could be recorded)

    def publish(self, rec) -> None:
        if type(rec) is not self._record:
            if isinstance(rec, (bytes, bytearray, memoryview)):
                self._pub(bytes(rec))
                self.published += 1
                return
            rec = self.codec.from_message(rec)
        self._pub(self._encode(*rec))
        self.published += 1

    def publish_bytes(self, data: bytes) -> None:
        self._pub(data)
        self.published += 1

    def get_subscription_count(self) -> int:
        return self.publisher.get_subscription_count()

    @property
    def topic_name(self) -> str:
        return self.publisher.topic_name


class SampleClock:
    """A node's ROS clock on sim time, driven by the stamps of the samples it acts on.

    In lockstep the bridge publishes /clock = t_k right before sample k, and every message of
    cycle k carries the stamp t_k: when a node acts on cycle k the newest /clock it could have
    received *is* t_k. So instead of a /clock subscription per process (one executor dispatch,
    a deserialisation and a callback every cycle) the node sets its clock's ROS time override
    from the stamp of each sample it accepts (``advance``: one C call, only when the time moves
    forward). ``node.get_clock()`` reads the same sim time, ``use_sim_time`` keeps its meaning
    (ROS time active, wall time never leaks in), and timers on the node's clock follow it.

    What the stamp cannot give -- a confirmation from the graph's clock that a cycle *ahead* of
    the loop is real (a late joiner's first sample, a gap; rabbit_runtime.window) -- comes from
    an occasional /clock reading: ``listen()`` subscribes to /clock until one message has come
    (the node's window asks for it when it needs the clock and has none newer than its samples),
    then the subscription goes again. It is also there from start-up until the first /clock after
    ``keep_s`` (the graph runs: a replay verification waits for a /clock reader before sample 0).
    ``attach`` adds the clocks of composed nodes (one follower per process, as share_time_source did).
    """

    def __init__(self, node, period_ns: int):
        self.node = node
        self.period_ns = int(period_ns)
        self.clocks = [node.get_clock()]
        self.ns = -1                 # newest time set [ns]
        self._sub = None
        self._listened = 0           # /clock messages taken by listen()
        self._requested_at = 0.0
        self.keep_s = 0.5
        from rclpy.time import Time
        self._Time = Time
        self._clock_type = node.get_clock().clock_type

    def attach(self, clock) -> None:
        if clock not in self.clocks:
            self.clocks.append(clock)
            if self.ns >= 0:
                clock.set_ros_time_override(self._Time(nanoseconds=self.ns, clock_type=self._clock_type))

    def advance_to(self, ns: int) -> None:
        """Sim time is ``ns`` (or later): set every attached clock's override if it moves forward."""
        if ns > self.ns:
            self.ns = ns
            t = self._Time(nanoseconds=ns, clock_type=self._clock_type)
            for c in self.clocks:
                c.set_ros_time_override(t)

    def advance(self, sec: int, nanosec: int) -> None:
        ns = sec * 1_000_000_000 + nanosec
        if ns > self.ns:
            self.advance_to(ns)

    def listen(self) -> None:
        """Take the next /clock messages: a raw subscription, dropped by the first message that comes
        more than ``keep_s`` after the last request (so one /clock reading per request, not per cycle)."""
        self._requested_at = time.monotonic()
        if self._sub is not None:
            return
        from rosgraph_msgs.msg import Clock
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        self._sub = self.node.create_subscription(Clock, topics.CLOCK, self._on_clock,
                                                  QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT),
                                                  raw=True)

    def listening(self) -> bool:
        return self._sub is not None

    def _on_clock(self, data) -> None:
        try:
            rec = codec_for("rosgraph_msgs/msg/Clock").decode(data)
        except CodecError:
            return
        self._listened += 1
        self.advance(rec.clock_sec, rec.clock_nanosec)
        if time.monotonic() - self._requested_at < self.keep_s:
            return
        sub, self._sub = self._sub, None
        if sub is not None:
            try:
                self.node.destroy_subscription(sub)
            except Exception:  # noqa: BLE001 - shutting down
                pass


def follow_samples(nodes, period_ns: int) -> Optional[SampleClock]:
    """Nodes on sim time (``use_sim_time`` true): drop rclpy's per-node /clock subscription and drive
    their clocks by a SampleClock (one for all of ``nodes``: one process). Returns it (None when the
    nodes are not on sim time: their clocks stay the system clock, as before)."""
    nodes = [n for n in nodes if bool(n.get_parameter("use_sim_time").value)]
    if not nodes:
        return None
    follower = SampleClock(nodes[0], period_ns)
    for n in nodes:
        ts = getattr(n, "_time_source", None)
        if ts is not None:
            ts.detach_node()          # its /clock subscription goes; the clock stays on ROS time
        follower.attach(n.get_clock())
        n.sample_clock = follower
    follower.listen()   # until the graph runs: the first /clock (and tools that wait for a /clock reader)
    return follower



class RawTakes:
    """Raw subscriptions of ``node`` that no executor serves, taken by their owner's loop.

    An executor's dispatch costs ~120 us a message here against ~2.5 us for ``take_message`` in a
    loop (docs/PERFORMANCE.md, "Recording in real time"); an observer that handles every per-cycle
    message (the recorder, the walk monitor) takes them itself. ``add`` subscribes ``topic`` (raw, on
    ``node``, which must be in no executor); ``take_all`` hands every waiting message of every topic,
    in the order added and oldest first, to its ``handle(data, info)``, and says how many.
    """

    def __init__(self, node):
        self.node = node
        self._takes: list = []   # (take_message, message class, handle)

    def add(self, msg_type, topic: str, qos, handle: Callable[[bytes, dict], None]):
        sub = self.node.create_subscription(msg_type, topic, _not_served, qos, raw=True)
        self._takes.append((sub.handle.take_message, msg_type, handle))
        return sub

    def take_all(self) -> int:
        n = 0
        for take, cls, handle in self._takes:
            while True:
                got = take(cls, True)
                if got is None:
                    break
                handle(got[0], got[1])
                n += 1
        return n


def _not_served(*_):
    raise AssertionError("a RawTakes subscription is taken by its owner's loop, not served by an executor")
