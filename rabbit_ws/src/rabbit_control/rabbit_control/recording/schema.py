"""Message definitions and type hashes of installed ROS 2 interfaces, as rosbag2 records them.

rosbag2 (Jazzy, ``rosbag2_cpp/message_definitions/local_message_definition_source.cpp``)
stores, for each topic type, one MCAP schema named ``pkg/msg/Type`` with encoding
``ros2msg`` whose data is the type's installed ``.msg`` text followed, for each nested
type not yet written (depth first, dependencies of one text in sorted order), by

    "\\n" + 80 "=" + "\\n" + "MSG: pkg/Type\\n" + that type's .msg text

where ``pkg/Type`` is spelled as it appears in the referring field (no ``/msg/``).
The channel's ``topic_type_hash`` metadata is the RIHS01 hash the rosidl generator
writes into ``share/<pkg>/msg/<Type>.json`` (the same hash the C type support
returns and the rmw reports for the topic).
"""
from __future__ import annotations

import json
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from rabbit_control.errors import RecordingError

ROS2MSG = "ros2msg"
DELIMITER = "=" * 80 + "\n"

# A field's type at the start of a line ("foo_msgs/Bar" in "foo_msgs/Bar[] bar"); the same
# pattern rosbag2 matches, so the dependency set (and so the text) is the same.
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset({"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16",
                         "uint16", "int32", "uint32", "int64", "uint64", "string"})
_NAME = r"[a-zA-Z][a-zA-Z0-9_]*"
_FIELD_NAME = re.compile(r"[a-zA-Z_][a-zA-Z0-9_]*")
_TYPE_NAME = re.compile(rf"^({_NAME})/(?:({_NAME})/)?({_NAME})$")


@dataclass(frozen=True)
class MessageDefinition:
    """One schema as it goes into the MCAP file: name ``pkg/msg/Type``, encoding, full text."""

    name: str
    encoding: str
    text: str


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """``pkg/msg/Type`` or ``pkg/Type`` -> (pkg, "msg", Type); RecordingError if malformed."""
    m = _TYPE_NAME.match(type_name)
    if not m:
        raise RecordingError(f"type name {type_name!r} is not of the form pkg/msg/Type")
    return m.group(1), m.group(2) or "msg", m.group(3)


def canonical_type_name(type_name: str) -> str:
    """The ``pkg/msg/Type`` spelling used for schema names and rosbag2's topic type."""
    pkg, ns, name = split_type_name(type_name)
    return f"{pkg}/{ns}/{name}"


def _share_file(type_name: str, ext: str) -> Path:
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    pkg, ns, name = split_type_name(type_name)
    try:
        share = Path(get_package_share_directory(pkg))
    except PackageNotFoundError:
        raise RecordingError(
            f"type {type_name}: package {pkg!r} is not in the ament index (AMENT_PREFIX_PATH); "
            "source env.sh or build the workspace") from None
    path = share / ns / f"{name}{ext}"
    if not path.is_file():
        raise RecordingError(f"type {type_name}: {path} does not exist (interface not installed?)")
    return path


@lru_cache(maxsize=None)
def _msg_text(type_name: str) -> str:
    text = _share_file(type_name, ".msg").read_text(encoding="utf-8")
    _check_built(type_name, text)
    return text


def msg_field_names(text: str) -> list[str]:
    """Field names declared in a .msg text (constants and comments left out)."""
    names = []
    for line in text.splitlines():
        parts = line.split("#", 1)[0].split(None, 1)  # type (may hold "<=N" bounds), rest
        if len(parts) < 2:
            continue
        m = _FIELD_NAME.match(parts[1])
        if m and not parts[1][m.end():].lstrip().startswith("="):  # "NAME = value" is a constant
            names.append(m.group(0))
    return names


def _check_built(type_name: str, text: str) -> None:
    """The .msg text must declare the fields of the built type (its generated .json): a
    definition edited after the last build would describe bytes the type does not produce."""
    path = _share_file(type_name, ".json")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        built = [f["name"] for f in doc["type_description_msg"]["type_description"]["fields"]]
    except (ValueError, KeyError, TypeError) as exc:
        raise RecordingError(f"type {type_name}: {path} is not a rosidl type description ({exc})") from None
    declared = msg_field_names(text)
    if declared != built and not (built == ["structure_needs_at_least_one_member"] and not declared):
        raise RecordingError(
            f"type {type_name}: the installed .msg declares fields {declared} but the built type "
            f"({path.name}) has {built}: the interface changed since the last build; rebuild the "
            "workspace (make build)")


def msg_dependencies(text: str, package: str) -> list[str]:
    """Nested types named in a .msg text, sorted, ``pkg/Type`` (package context for bare names)."""
    deps: set[str] = set()
    for m in _FIELD_TYPE.finditer(text):
        t = m.group(1)
        if t in _PRIMITIVES:
            continue
        deps.add(t if "/" in t else f"{package}/{t}")
    return sorted(deps)


_MAX_DEPTH = 50  # rosbag2's ROSBAG2_CPP_LOCAL_MESSAGE_DEFINITION_SOURCE_MAX_RECURSION_DEPTH


@lru_cache(maxsize=None)
def message_definition(type_name: str) -> MessageDefinition:
    """The ros2msg schema of an installed type, nested definitions expanded as rosbag2 does."""
    root = canonical_type_name(type_name)
    seen: set[str] = set()

    def expand(name: str, depth: int) -> str:
        if depth <= 0:
            raise RecordingError(f"type {root}: nested definitions deeper than {_MAX_DEPTH} levels")
        text = _msg_text(canonical_type_name(name))
        out = text
        for dep in msg_dependencies(text, split_type_name(name)[0]):
            if dep not in seen:
                seen.add(dep)
                out += "\n" + DELIMITER + f"MSG: {dep}\n" + expand(dep, depth - 1)
        return out

    return MessageDefinition(name=root, encoding=ROS2MSG, text=expand(root, _MAX_DEPTH))


@lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """The RIHS01 type-description hash (``RIHS01_<64 hex>``) of an installed type."""
    root = canonical_type_name(type_name)
    path = _share_file(root, ".json")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        for entry in doc["type_hashes"]:
            if entry["type_name"] == root:
                return str(entry["hash_string"])
    except (ValueError, KeyError, TypeError) as exc:
        raise RecordingError(f"type {root}: {path} is not a rosidl type description ({exc})") from None
    raise RecordingError(f"type {root}: {path} lists no hash for the type itself")


def type_name_of(msg_class: type) -> str:
    """``pkg/msg/Type`` of a generated rosidl Python message class (or instance)."""
    cls = msg_class if isinstance(msg_class, type) else type(msg_class)
    parts = cls.__module__.split(".")
    if len(parts) < 2 or parts[1] not in ("msg", "srv", "action"):
        raise RecordingError(f"{cls.__module__}.{cls.__name__} is not a generated ROS 2 interface")
    return f"{parts[0]}/{parts[1]}/{cls.__name__}"


__all__ = ["MessageDefinition", "ROS2MSG", "DELIMITER", "split_type_name", "canonical_type_name",
           "msg_dependencies", "msg_field_names", "message_definition", "type_hash", "type_name_of"]
