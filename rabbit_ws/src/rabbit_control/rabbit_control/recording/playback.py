"""Playback of a recording (the core of the replayer node; no rclpy).

``Playback``: every recorded topic (or a selection), remapped (``old:=new``), timed by the
bag's log times divided by ``rate`` or as fast as possible, looped on request, /clock from
the bag (``clock="bag"``), generated from the log times (``"log_time"``) or not at all
(``"none"``). The node shell is ``rabbit_control.nodes.replayer``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Iterable, Iterator, Mapping, Optional, Sequence, Tuple

from rabbit_control.errors import RecordingError
from rabbit_control.recording.qos import QosProfile
from rabbit_control.recording.reader import BagReader
from rabbit_runtime.topics import absolute as T   # the names recordings store

CLOCK_MODES = ("bag", "log_time", "none")


def parse_remaps(items: Iterable[str]) -> Dict[str, str]:
    """``["/a:=/b", ...]`` -> ``{"/a": "/b"}``; empty items are ignored.

    Raises:
        RecordingError: an item is not ``OLD:=NEW`` with absolute topic names, or OLD twice.
    """
    out: Dict[str, str] = {}
    for item in items:
        if not item:
            continue
        old, sep, new = item.partition(":=")
        if not sep or not old.startswith("/") or not new.startswith("/") or len(old) < 2 or len(new) < 2:
            raise RecordingError(f"remap {item!r}: expected OLD:=NEW with absolute topic names "
                                 "(e.g. /rabbit/hw/sensors:=/replay/sensors)")
        if old in out:
            raise RecordingError(f"remap {item!r}: {old} is already remapped to {out[old]}")
        out[old] = new
    return out


def rclpy_qos_settings(profiles: Sequence[QosProfile]) -> Tuple[str, str, int]:
    """(reliability, durability, depth) for a publisher offering what the recorded publishers
    offered: reliable / transient_local only if every recorded profile was; depth their largest
    keep-last depth. When none is known (rosbag2 records ``history: unknown``, depth 0): 1 for a
    latched topic (its last value), else 1000, so that playing as fast as possible does not push
    unacknowledged samples out of a reliable writer's history."""
    rel = "reliable" if profiles and all(p.reliability == "reliable" for p in profiles) else "best_effort"
    dur = ("transient_local" if profiles and all(p.durability == "transient_local" for p in profiles)
           else "volatile")
    depths = [p.depth for p in profiles if p.history == "keep_last" and p.depth > 0]
    return rel, dur, max(depths) if depths else (1 if dur == "transient_local" else 1000)


@dataclass(frozen=True)
class PlayItem:
    """One message to publish: ``due_s`` after the start of the pass (0 when as fast as possible)."""

    due_s: float
    topic: str            # the topic it is published on (after remapping)
    data: bytes           # CDR; for a generated /clock, empty (the shell builds the Clock)
    log_time_ns: int
    generated_clock: bool = False


@dataclass(frozen=True)
class PlayTopic:
    source: str
    topic: str
    type_name: str
    qos_profiles: Tuple[QosProfile, ...]


class Playback:
    """What to publish, where and when, from a BagReader. One ``schedule()`` call is one pass.

    Raises:
        RecordingError: a bad rate, an unknown clock mode, a selected topic that is not in
            the recording, a remap onto a topic of another type.
    """

    def __init__(self, reader: BagReader, *, rate: float = 1.0, fast: bool = False,
                 topics: Optional[Sequence[str]] = None, remap: Mapping[str, str] | Sequence[str] = (),
                 clock: str = "bag") -> None:
        if not (rate > 0 and rate < float("inf")):
            raise RecordingError(f"playback rate must be a positive number, got {rate!r}")
        if clock not in CLOCK_MODES:
            raise RecordingError(f"clock {clock!r}: choose one of {', '.join(CLOCK_MODES)}")
        self.reader, self.rate, self.fast, self.clock = reader, float(rate), bool(fast), clock
        self.remap = dict(remap) if isinstance(remap, Mapping) else parse_remaps(remap)
        recorded = reader.topics
        wanted = [t for t in (topics or []) if t]
        unknown = [t for t in wanted if t not in recorded]
        if unknown:
            raise RecordingError(f"{reader.path}: no topic {', '.join(unknown)} in the recording "
                                 f"(recorded: {', '.join(sorted(recorded))})")
        selected = set(wanted) if wanted else set(recorded)
        selected.discard(T.CLOCK)
        if clock == "bag" and T.CLOCK in recorded:
            selected.add(T.CLOCK)
        bad_remaps = [old for old in self.remap if old not in recorded]
        if bad_remaps:
            raise RecordingError(f"remap of {', '.join(bad_remaps)}: not a topic of the recording")
        self.topics: Dict[str, PlayTopic] = {}
        by_dest: Dict[str, PlayTopic] = {}
        for name in sorted(selected):
            info = recorded[name]
            dest = self.remap.get(name, name)
            pt = PlayTopic(name, dest, info.type_name, tuple(info.qos_profiles))
            other = by_dest.get(dest)
            if other is not None and other.type_name != pt.type_name:
                raise RecordingError(f"remap: {name} ({pt.type_name}) and {other.source} ({other.type_name}) "
                                     f"would both be published on {dest}")
            self.topics[name] = by_dest[dest] = pt
        self.clock_topic = self.remap.get(T.CLOCK, T.CLOCK)
        if clock == "log_time" and self.clock_topic in by_dest and by_dest[self.clock_topic].source != T.CLOCK:
            raise RecordingError(f"remap: {by_dest[self.clock_topic].source} would be published on the generated "
                                 f"clock's topic {self.clock_topic}")

    @property
    def publishes(self) -> Dict[str, str]:
        """``{topic published: type}``, including a generated /clock."""
        out = {pt.topic: pt.type_name for pt in self.topics.values()}
        if self.clock == "log_time":
            out[self.clock_topic] = "rosgraph_msgs/msg/Clock"
        return out

    def schedule(self) -> Iterator[PlayItem]:
        """One pass over the recording, in file order (log-time order for a recorder's file); a
        message whose log time is earlier than its predecessor's is due at once."""
        first: Optional[int] = None
        last_clock = -1
        for m in self.reader.messages(set(self.topics)):
            if first is None:
                first = m.log_time_ns
            due = 0.0 if self.fast else max(0, m.log_time_ns - first) * 1e-9 / self.rate
            if self.clock == "log_time" and m.log_time_ns > last_clock:
                last_clock = m.log_time_ns
                yield PlayItem(due, self.clock_topic, b"", m.log_time_ns, generated_clock=True)
            yield PlayItem(due, self.topics[m.topic].topic, m.data, m.log_time_ns)
