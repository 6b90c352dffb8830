"""QoS profiles as rosbag2 (Jazzy, metadata version 9) serialises them.

rosbag2_storage/src/rosbag2_storage/qos.cpp writes a topic's ``offered_qos_profiles``
as the YAML dump (yaml-cpp block style) of a list of maps with every key:
history, depth, reliability, durability, deadline {sec, nsec}, lifespan {sec, nsec},
liveliness, liveliness_lease_duration {sec, nsec}, avoid_ros_namespace_conventions.
Policies are the rmw string names (``keep_last``, ``reliable``, ``volatile``,
``automatic``, ``system_default``, ``best_available``, ``unknown``); durations are
rmw_time_t split into whole seconds and nanoseconds. No rclpy import here: an rclpy
QoSProfile is converted by duck typing (``QosProfile.from_rclpy``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable, Sequence

import yaml

from rabbit_control.errors import RecordingError

HISTORY = ("system_default", "keep_last", "keep_all", "unknown")
RELIABILITY = ("system_default", "reliable", "best_effort", "unknown", "best_available")
DURABILITY = ("system_default", "transient_local", "volatile", "unknown", "best_available")
LIVELINESS = ("system_default", "automatic", "manual_by_node", "manual_by_topic", "unknown",
              "best_available")

# RMW_DURATION_INFINITE = {9223372036 s, 854775807 ns}: what the rmw reports for "no limit".
INFINITE_NS = 9_223_372_036_854_775_807
# What Foxy's rmw implementations reported for "no limit" before RMW_DURATION_INFINITE; rosbag2
# reads them as infinite (rosbag2_storage/src/rosbag2_storage/qos.cpp, convert<rmw_time_t>::decode:
# RMW_FASTRTPS_FOXY_INFINITE, RMW_CONNEXT_FOXY_INFINITE; Cyclone's equals INFINITE_NS).
FOXY_INFINITE = ((0x7FFFFFFF, 0xFFFFFFFF), (0x7FFFFFFF, 0x7FFFFFFF))
KEYS = ("history", "depth", "reliability", "durability", "deadline", "lifespan", "liveliness",
        "liveliness_lease_duration", "avoid_ros_namespace_conventions")


def _policy(value: Any, allowed: Sequence[str], what: str) -> str:
    name = getattr(value, "name", value)  # rclpy enums carry .name ("KEEP_LAST")
    name = str(name).lower()
    if name not in allowed:
        raise RecordingError(f"QoS {what} {value!r} is not one of {', '.join(allowed)}")
    return name


def _duration_ns(value: Any, what: str) -> int:
    ns = getattr(value, "nanoseconds", value)  # rclpy Duration carries .nanoseconds
    if isinstance(ns, bool) or not isinstance(ns, int) or ns < 0:
        raise RecordingError(f"QoS {what} must be a non-negative integer of nanoseconds, got {value!r}")
    return ns


@dataclass(frozen=True)
class QosProfile:
    """One offered QoS profile; durations in ns (0 = rmw default, INFINITE_NS = none)."""

    history: str = "keep_last"
    depth: int = 10
    reliability: str = "reliable"
    durability: str = "volatile"
    deadline_ns: int = 0
    lifespan_ns: int = 0
    liveliness: str = "system_default"
    liveliness_lease_duration_ns: int = 0
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "history", _policy(self.history, HISTORY, "history"))
        object.__setattr__(self, "reliability", _policy(self.reliability, RELIABILITY, "reliability"))
        object.__setattr__(self, "durability", _policy(self.durability, DURABILITY, "durability"))
        object.__setattr__(self, "liveliness", _policy(self.liveliness, LIVELINESS, "liveliness"))
        for f in ("deadline_ns", "lifespan_ns", "liveliness_lease_duration_ns"):
            object.__setattr__(self, f, _duration_ns(getattr(self, f), f))
        if isinstance(self.depth, bool) or not isinstance(self.depth, int) or self.depth < 0:
            raise RecordingError(f"QoS depth must be a non-negative integer, got {self.depth!r}")

    @classmethod
    def offered(cls, reliability: str = "reliable", durability: str = "volatile") -> "QosProfile":
        """A publisher's profile as the graph reports it to a recorder (rmw_fastrtps, Jazzy):
        history unknown, depth 0, infinite deadline/lifespan/lease, automatic liveliness."""
        return cls(history="unknown", depth=0, reliability=reliability, durability=durability,
                   deadline_ns=INFINITE_NS, lifespan_ns=INFINITE_NS, liveliness="automatic",
                   liveliness_lease_duration_ns=INFINITE_NS)

    @classmethod
    def from_rclpy(cls, profile: Any) -> "QosProfile":
        """From an rclpy ``QoSProfile`` (or anything with its attributes), without importing rclpy."""
        try:
            return cls(history=profile.history, depth=int(profile.depth),
                       reliability=profile.reliability, durability=profile.durability,
                       deadline_ns=profile.deadline, lifespan_ns=profile.lifespan,
                       liveliness=profile.liveliness,
                       liveliness_lease_duration_ns=profile.liveliness_lease_duration,
                       avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))
        except AttributeError as exc:
            raise RecordingError(f"{profile!r} is not a QoS profile: {exc}") from None

    def to_dict(self) -> dict[str, Any]:
        """The YAML map rosbag2 writes for this profile (every key, rosbag2's key order)."""
        def t(ns: int) -> dict[str, int]:
            return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}
        return {"history": self.history, "depth": self.depth, "reliability": self.reliability,
                "durability": self.durability, "deadline": t(self.deadline_ns),
                "lifespan": t(self.lifespan_ns), "liveliness": self.liveliness,
                "liveliness_lease_duration": t(self.liveliness_lease_duration_ns),
                "avoid_ros_namespace_conventions": self.avoid_ros_namespace_conventions}

    @classmethod
    def from_dict(cls, d: Any, where: str = "offered_qos_profiles") -> "QosProfile":
        """Parse one map as rosbag2 reads it (policies as names or rmw integers)."""
        if not isinstance(d, dict):
            raise RecordingError(f"{where}: a QoS profile must be a map, got {d!r}")
        missing = [k for k in KEYS if k not in d]
        if missing:
            raise RecordingError(f"{where}: QoS profile lacks {', '.join(missing)}")

        def pol(key: str, names: Sequence[str]) -> str:
            v = d[key]
            if isinstance(v, int) and not isinstance(v, bool):  # metadata version <= 8: enum value
                if not 0 <= v < len(names):
                    raise RecordingError(f"{where}: {key} {v} out of range")
                return names[v]
            return v

        def ns(key: str) -> int:
            v = d[key]
            if not isinstance(v, dict) or "sec" not in v or "nsec" not in v:
                raise RecordingError(f"{where}: {key} must be a map with sec and nsec, got {v!r}")
            try:
                sec, nsec = int(v["sec"]), int(v["nsec"])
            except (TypeError, ValueError):
                raise RecordingError(f"{where}: {key} sec and nsec must be integers, got {v!r}") from None
            if (sec, nsec) in FOXY_INFINITE:
                return INFINITE_NS
            return sec * 1_000_000_000 + nsec

        return cls(history=pol("history", HISTORY), depth=int(d["depth"]),
                   reliability=pol("reliability", RELIABILITY), durability=pol("durability", DURABILITY),
                   deadline_ns=ns("deadline"), lifespan_ns=ns("lifespan"),
                   liveliness=pol("liveliness", LIVELINESS),
                   liveliness_lease_duration_ns=ns("liveliness_lease_duration"),
                   avoid_ros_namespace_conventions=bool(d["avoid_ros_namespace_conventions"]))


def _dump_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def dump_qos_profiles(profiles: Iterable[QosProfile]) -> str:
    """The ``offered_qos_profiles`` string, laid out as yaml-cpp's ``YAML::Dump`` writes it."""
    lines: list[str] = []
    for p in profiles:
        first = True
        for key, value in p.to_dict().items():
            lead = "- " if first else "  "
            first = False
            if isinstance(value, dict):
                lines.append(f"{lead}{key}:")
                lines.extend(f"    {k}: {_dump_value(x)}" for k, x in value.items())
            else:
                lines.append(f"{lead}{key}: {_dump_value(value)}")
    return "\n".join(lines) if lines else "[]"


def parse_qos_profiles(text: str, where: str = "offered_qos_profiles") -> list[QosProfile]:
    """Inverse of ``dump_qos_profiles`` (also accepts rosbag2's older integer policies)."""
    if text == "":
        return []
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise RecordingError(f"{where}: not YAML ({exc})") from None
    if not isinstance(doc, list):
        raise RecordingError(f"{where}: must be a YAML list of profiles, got {type(doc).__name__}")
    return [QosProfile.from_dict(d, f"{where}[{i}]") for i, d in enumerate(doc)]


__all__ = ["QosProfile", "INFINITE_NS", "FOXY_INFINITE", "KEYS", "dump_qos_profiles", "parse_qos_profiles"]
