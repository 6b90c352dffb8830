"""``rabbit replay FILE --repair OUT``: rewrite a recording as a complete, valid bag.

The source is read with recovery (every intact chunk, before and after any damage), and
everything it still holds is written again through ``BagWriter``: the topics with their
recorded schemas, QoS (rewritten in metadata version 9's string policies) and type
hashes, every intact message with its log and publish times and sequence number, every
metadata record but ``rosbag2`` and every attachment; then a new summary, message and
chunk indexes, and a ``rosbag2`` metadata record in rosbag2 Jazzy's format (version 9,
``offered_qos_profiles`` as YAML sequences of maps), keeping the old record's
``custom_data`` and ``ros_distro``. A file with an older or malformed rosbag2 record, a
missing summary or damaged chunks comes out as a bag that ``BagReader`` (and rosbag2's
MCAP storage) reads without recovery. What could not be kept is listed, never dropped
silently. The output is read back and checked before the result is returned.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

from rabbit_control.errors import RecordingError
from rabbit_control.recording.reader import BagReader, Damage
from rabbit_control.recording.schema import MessageDefinition
from rabbit_control.recording.writer import LIBRARY, METADATA_VERSION, BagWriter


@dataclass
class RepairResult:
    """What ``repair`` wrote (per topic), carried over and could not keep."""

    source: Path
    output: Path
    kept: dict[str, int] = field(default_factory=dict)        # topic -> messages written
    metadata_records: list[str] = field(default_factory=list)  # names carried over
    attachments: int = 0
    damage: list[Damage] = field(default_factory=list)
    lost_messages: Optional[dict[str, int]] = None            # from the source's statistics, if intact
    not_written: dict[str, str] = field(default_factory=dict)  # topic -> why (with its count)
    notes: list[str] = field(default_factory=list)

    @property
    def lost_anything(self) -> bool:
        return bool(self.not_written) or any(
            not (d.no_message_lost and not d.orphans and not d.lost_records) for d in self.damage)

    def describe(self) -> str:
        total = sum(self.kept.values())
        lines = [f"repair: {self.source} -> {self.output}",
                 f"kept:   {total} messages on {len(self.kept)} topics, "
                 f"{len(self.metadata_records)} metadata records"
                 f"{' (' + ', '.join(self.metadata_records) + ')' if self.metadata_records else ''}, "
                 f"{self.attachments} attachments"]
        lines += [f"        {t:32s} {n:8d} msgs" for t, n in self.kept.items()]
        lines += [f"note:   {n}" for n in self.notes]
        for d in self.damage:
            lines.append(f"lost:   {d}" if not d.no_message_lost else f"fixed:  {d}")
            lines += [f"        {t}" for t in d.topics]
        for t, why in self.not_written.items():
            lines.append(f"lost:   topic {t}: {why}")
        if self.lost_messages:
            lines.append("lost per topic (the source's statistics): "
                         + ", ".join(f"{t} {n}" for t, n in sorted(self.lost_messages.items())))
        if not self.lost_anything:
            lines.append("lost:   nothing")
        return "\n".join(lines)


def _old_rosbag2_record(reader: BagReader, notes: list[str]) -> dict[str, Any]:
    """The source's rosbag2 metadata record, parsed ({} if absent or unreadable), with a note
    saying what was wrong with its format."""
    try:
        meta = reader.rosbag2_metadata
    except RecordingError as exc:
        notes.append(f"the old rosbag2 metadata record is unreadable ({exc}); written anew")
        return {}
    if meta is None:
        notes.append("the source has no rosbag2 metadata record; one is written")
        return {}
    problems = []
    if meta.get("version") != METADATA_VERSION:
        problems.append(f"version {meta.get('version')!r}")
    for t in meta.get("topics_with_message_count") or []:
        qos = (t.get("topic_metadata") or {}).get("offered_qos_profiles") if isinstance(t, dict) else None
        if not isinstance(qos, list):
            problems.append("offered_qos_profiles as a string, not a YAML sequence")
            break
    notes.append("rosbag2 metadata record rewritten in version 9"
                 + (f" (the old one had {', '.join(problems)})" if problems else ""))
    return meta


def repair(source: str | os.PathLike[str], output: str | os.PathLike[str], *,
           compression: Optional[str] = None) -> RepairResult:
    """Rewrite ``source`` (a file or rosbag2 directory, possibly damaged) as ``output``.

    ``compression``: the output's chunk compression ("zstd", "lz4", "none"); default: the
    source's when all its intact chunks share one, else zstd.

    Raises:
        RecordingError: the source cannot be opened at all, the output exists or is the
            source, or the output does not read back as what was written.
    """
    src, out = Path(source), Path(output)
    if out.exists():
        raise RecordingError(f"{out}: exists; --repair writes a new file (give another path)")
    reader = BagReader(src, recover=True)
    if any(out.resolve() == p.resolve() for p in reader.files):
        raise RecordingError(f"{out}: is the recording being repaired; give another path")
    res = RepairResult(src, out, damage=list(reader.damage), lost_messages=reader.lost_messages)
    old = _old_rosbag2_record(reader, res.notes)
    if compression is None:
        found = reader.chunk_compressions
        compression = {"": "none", "zstd": "zstd", "lz4": "lz4"}.get(found.pop(), "zstd") if len(found) == 1 \
            else "zstd"
    custom = old.get("custom_data") if isinstance(old.get("custom_data"), dict) else None
    distro = old.get("ros_distro")
    if not isinstance(distro, str):
        distro = "jazzy" if reader.library.startswith(LIBRARY.split(";")[0]) else ""
    ok_topics: set[str] = set()
    try:
        with BagWriter(out, compression=compression, ros_distro=distro,
                       custom_data={str(k): str(v) for k, v in custom.items()} if custom else None) as w:
            for name, data in reader.metadata_records:
                if name != "rosbag2":
                    w.add_metadata(name, data)
                    res.metadata_records.append(name)
            for info in reader.topics.values():
                if not info.type_name:
                    res.not_written[info.name] = (f"{info.message_count} messages: the channel has no schema, "
                                                  "which a rosbag2 bag needs for every topic")
                    continue
                if info.name in reader.qos_problems:
                    res.notes.append(f"topic {info.name}: {reader.qos_problems[info.name]}; written with no "
                                     "offered QoS profile")
                try:
                    w.add_topic(info.name, info.type_name, list(info.qos_profiles) or [],
                                definition=MessageDefinition(info.type_name, info.schema_encoding, info.schema_text),
                                topic_type_hash=info.type_hash)
                except RecordingError as exc:
                    res.not_written[info.name] = f"{info.message_count} messages: {exc}"
                    continue
                ok_topics.add(info.name)
            for m in reader.messages(ok_topics):
                w.write(m.topic, m.data, m.log_time_ns, m.publish_time_ns, sequence=m.sequence)
            for a in reader.attachments():
                w.add_attachment(a.name, a.media_type, a.data, log_time_ns=a.log_time, create_time_ns=a.create_time)
                res.attachments += 1
            res.kept = {t: n for t, n in w.counts.items()}
    except BaseException:
        out.unlink(missing_ok=True)
        raise
    back = BagReader(out)  # strict: the repaired bag must read without recovery
    got = {t: i.message_count for t, i in back.topics.items()}
    if got != res.kept:
        raise RecordingError(f"{out}: the repaired bag reads back {got}, not the {res.kept} written")
    return res


__all__ = ["repair", "RepairResult"]
