"""Compare a recorded run with a re-produced one: the core of ``rabbit replay --verify``.

A lockstep run is deterministic (docs/CONVENTIONS.md, "Time"): fed the same sensor messages, fresh nodes
must publish the same messages. The comparison is exact: every field, floats
bit-for-bit (``-0.0 != 0.0``; a NaN equals only the same NaN bits), header stamps
included. Messages are keyed by (topic, cycle); the first difference is reported with
the topic, the cycle, the field path (``effort[2]``, ``header.stamp.nanosec``) and both
values. Messages may be rclpy message objects, objects decoded from a bag (mcap_ros2),
or CDR bytes together with a ``decode(topic, bytes)`` function.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Iterator, Mapping, Optional

from rabbit_control.errors import RecordingError
from rabbit_runtime.topics import absolute as T   # the names recordings store
from rabbit_runtime.cycles import default_clock

# The graph's output topics (docs/CONVENTIONS.md), compared by `rabbit replay --verify`.
OUTPUT_TOPICS = (T.JOINT_STATES, T.CONTACTS, T.STATE, T.PHASE, T.HZD_STATUS, T.HW_COMMAND)
SAMPLE_PERIOD_NS = default_clock().period_ns  # one control cycle, from the parameter file (CONVENTIONS "Time")

Decode = Callable[[str, bytes], Any]
MISSING = object()


@dataclass(frozen=True)
class Divergence:
    """The first place where the re-produced stream differs from the recording."""

    topic: str
    cycle: int
    field: str          # path inside the message; "" when a whole message is missing or extra
    recorded: Any
    produced: Any
    reason: str         # "value differs", "not re-produced", "not in the recording", ...

    def __str__(self) -> str:
        where = f"topic {self.topic}, cycle {self.cycle}" + (f", field {self.field}" if self.field else "")
        return f"{where}: {self.reason}: recorded {_show(self.recorded)}, produced {_show(self.produced)}"


def _show(v: Any) -> str:
    if v is MISSING:
        return "(nothing)"
    if isinstance(v, float):
        return f"{v!r} (0x{struct.unpack('<Q', struct.pack('<d', v))[0]:016x})"
    return repr(v)


# ---- field walk -------------------------------------------------------------------
def field_names(msg: Any) -> Optional[list[str]]:
    """Field names of a message object (rclpy or mcap_ros2), or None for a non-message value."""
    getter = getattr(type(msg), "get_fields_and_field_types", None)
    if getter is not None:
        return list(getter().keys())
    slots = getattr(type(msg), "__slots__", None)
    if slots and hasattr(msg, "_type"):  # mcap_ros2 dynamic message
        return list(slots)
    return None


def _as_sequence(v: Any) -> Optional[list[Any]]:
    if isinstance(v, (str, int, float, bool)):
        return None
    if isinstance(v, (bytes, bytearray, list, tuple)):
        return list(v)  # uint8[] / byte[] as bytes: compared as integers
    tolist = getattr(v, "tolist", None)  # numpy arrays, array.array
    if tolist is None:
        return None
    out = tolist()
    return out if isinstance(out, list) else None


def _scalar(v: Any) -> Any:
    item = getattr(v, "item", None)  # numpy scalars
    return item() if item is not None and not isinstance(v, (int, float, bool, str)) else v


def _float_bits(x: float) -> bytes:
    return struct.pack("<d", x)


def _same_leaf(a: Any, b: Any) -> bool:
    """Exact equality; floats by their IEEE-754 bits, bools only equal to bools."""
    a, b = _scalar(a), _scalar(b)
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b) and a == b
    if isinstance(a, float) or isinstance(b, float):
        return (isinstance(a, (int, float)) and isinstance(b, (int, float))
                and _float_bits(float(a)) == _float_bits(float(b)))
    if isinstance(a, int) and isinstance(b, int):
        return a == b
    return type(a) is type(b) and a == b


def first_difference(recorded: Any, produced: Any, path: str = "") -> Optional[tuple[str, Any, Any]]:
    """The first field (depth first, declaration order) where two messages differ, or None."""
    names_a, names_b = field_names(recorded), field_names(produced)
    if names_a is not None or names_b is not None:
        if names_a != names_b:
            return (path or "<type>", _type_of(recorded), _type_of(produced))
        for name in names_a or []:
            d = first_difference(getattr(recorded, name), getattr(produced, name),
                                 f"{path}.{name}" if path else name)
            if d is not None:
                return d
        return None
    seq_a, seq_b = _as_sequence(recorded), _as_sequence(produced)
    if seq_a is not None or seq_b is not None:
        if seq_a is None or seq_b is None:
            return (path, recorded, produced)
        if len(seq_a) != len(seq_b):
            return (f"{path}.length" if path else "length", len(seq_a), len(seq_b))
        for i, (x, y) in enumerate(zip(seq_a, seq_b)):
            d = first_difference(x, y, f"{path}[{i}]")
            if d is not None:
                return d
        return None
    return None if _same_leaf(recorded, produced) else (path, _scalar(recorded), _scalar(produced))


def _type_of(msg: Any) -> str:
    return getattr(msg, "_type", None) or f"{type(msg).__module__}.{type(msg).__name__}"


# ---- cycles -------------------------------------------------------------------------
def cycle_of(msg: Any) -> int:
    """The sensor cycle a message answers: its ``cycle`` field, else header stamp / 1.5 ms."""
    cycle = getattr(msg, "cycle", None)
    if cycle is not None:
        return int(cycle)
    stamp = getattr(getattr(msg, "header", None), "stamp", None)
    if stamp is None:
        raise RecordingError(f"{_type_of(msg)} has neither a cycle field nor a header stamp")
    ns = int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
    cycle, rem = divmod(ns, SAMPLE_PERIOD_NS)
    if rem:
        raise RecordingError(f"{_type_of(msg)} stamped {ns} ns, not on the 1.5 ms cycle grid")
    return cycle


# ---- stream comparison --------------------------------------------------------------
class Verifier:
    """Feed re-produced messages as they come; the first divergence is kept and returned."""

    def __init__(self, recorded: Mapping[str, Mapping[int, Any]], *, decode: Optional[Decode] = None) -> None:
        self._recorded = recorded
        self._decode = decode
        self._seen: dict[str, set[int]] = {t: set() for t in recorded}
        self.divergence: Optional[Divergence] = None
        self.compared = 0

    def _materialise(self, topic: str, msg: Any) -> Any:
        if isinstance(msg, (bytes, bytearray, memoryview)):
            if self._decode is None:
                raise RecordingError(f"topic {topic}: CDR bytes given without a decode function")
            return self._decode(topic, bytes(msg))
        return msg

    def feed(self, topic: str, cycle: int, msg: Any) -> Optional[Divergence]:
        """Compare one re-produced message with the recording's message of the same topic and cycle."""
        if self.divergence is not None:
            return self.divergence
        if topic not in self._recorded:
            return None  # not an output topic under comparison
        seen = self._seen[topic]
        if cycle in seen:
            self.divergence = Divergence(topic, cycle, "", MISSING, "a second message",
                                         "produced twice for one cycle")
            return self.divergence
        seen.add(cycle)
        rec = self._recorded[topic].get(cycle, MISSING)
        if rec is MISSING:
            self.divergence = Divergence(topic, cycle, "", MISSING, "a message", "not in the recording")
            return self.divergence
        self.compared += 1
        if isinstance(rec, (bytes, bytearray)) and isinstance(msg, (bytes, bytearray)) and rec == msg:
            return None  # byte-identical CDR: equal in every field
        d = first_difference(self._materialise(topic, rec), self._materialise(topic, msg))
        if d is not None:
            self.divergence = Divergence(topic, cycle, d[0], d[1], d[2], "value differs")
        return self.divergence

    def finish(self, *, through_cycle: Optional[int] = None) -> Optional[Divergence]:
        """After the stream: the earliest recorded message never re-produced (up to ``through_cycle``)."""
        if self.divergence is not None:
            return self.divergence
        missing: list[tuple[int, str]] = []
        for topic, by_cycle in self._recorded.items():
            for cycle in by_cycle:
                if cycle not in self._seen[topic] and (through_cycle is None or cycle <= through_cycle):
                    missing.append((cycle, topic))
        if missing:
            cycle, topic = min(missing)
            self.divergence = Divergence(topic, cycle, "", "a message", MISSING, "not re-produced")
        return self.divergence


def compare(recorded: Mapping[str, Mapping[int, Any]], produced: Iterable[tuple[str, int, Any]], *,
            decode: Optional[Decode] = None, through_cycle: Optional[int] = None) -> Optional[Divergence]:
    """The first divergence between a recording and a re-produced ``(topic, cycle, msg)`` stream."""
    v = Verifier(recorded, decode=decode)
    for topic, cycle, msg in produced:
        if v.feed(topic, cycle, msg) is not None:
            return v.divergence
    return v.finish(through_cycle=through_cycle)


def keyed_by_cycle(messages: Iterable[tuple[str, Any]], *,
                   topics: Iterable[str] = OUTPUT_TOPICS) -> dict[str, dict[int, Any]]:
    """``{topic: {cycle: msg}}`` from ``(topic, msg)`` pairs; RecordingError on a repeated cycle."""
    out: dict[str, dict[int, Any]] = {t: {} for t in topics}
    for topic, msg in messages:
        if topic not in out:
            continue
        cycle = cycle_of(msg)
        if cycle in out[topic]:
            raise RecordingError(f"topic {topic}: two recorded messages for cycle {cycle}")
        out[topic][cycle] = msg
    return out


def recorded_outputs(reader: Any, topics: Iterable[str] = OUTPUT_TOPICS) -> dict[str, dict[int, Any]]:
    """The output topics of a BagReader, decoded from the embedded schemas, keyed by cycle."""
    present = [t for t in topics if t in reader.topics]
    return keyed_by_cycle(((m.topic, obj) for m, obj in reader.decoded(present)), topics=present)


def produced_stream(pairs: Iterable[tuple[str, Any]]) -> Iterator[tuple[str, int, Any]]:
    """``(topic, msg)`` -> ``(topic, cycle, msg)`` using ``cycle_of``."""
    for topic, msg in pairs:
        yield topic, cycle_of(msg), msg


__all__ = ["OUTPUT_TOPICS", "Divergence", "Verifier", "compare", "first_difference", "field_names",
           "cycle_of", "keyed_by_cycle", "recorded_outputs", "produced_stream"]
