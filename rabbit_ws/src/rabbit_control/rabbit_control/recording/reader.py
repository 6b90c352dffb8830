"""Read recordings: a bare ``.mcap`` file or a rosbag2 directory (metadata.yaml + .mcap files).

Messages are decoded from the schemas embedded in the file (``mcap_ros2``), so a bag can
be read without the workspace that produced it. A file that is truncated (the recorder
was killed) or corrupt raises RecordingError naming the file and the byte offset; with
``recover=True`` the reader keeps the readable prefix instead: every complete, intact
chunk before the damage. A topic whose type cannot be decoded (no ros2msg schema) is
skipped by the decoding iterators with a warning.
"""
from __future__ import annotations

import io
import logging
import os
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping, Optional

import yaml
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema, Statistics
from mcap.stream_reader import MAGIC_SIZE, breakup_chunk

from rabbit_control.errors import RecordingError
from rabbit_control.recording.qos import QosProfile, parse_qos_profiles
from rabbit_control.recording.schema import ROS2MSG

log = logging.getLogger(__name__)

MAGIC = bytes((137, 77, 67, 65, 80, 48, 13, 10))
_RECORD_HEAD = 9  # opcode (1 B) + length (8 B)


@dataclass(frozen=True)
class TopicInfo:
    """A recorded topic: ``pkg/msg/Type``, message count, offered QoS, type hash, schema."""

    name: str
    type_name: str
    message_count: int
    message_encoding: str
    qos_profiles: tuple[QosProfile, ...]
    type_hash: str
    schema_encoding: str
    schema_text: str


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: CDR bytes and its receive (log) and send (publish) times [ns]."""

    topic: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes
    sequence: int = 0


@dataclass(frozen=True)
class Damage:
    """Where a file stops being readable: byte offset, file size, what is wrong."""

    file: Path
    offset: int
    file_size: int
    reason: str

    def __str__(self) -> str:
        return f"{self.file}: at byte {self.offset} of {self.file_size}: {self.reason}"


class _Damaged(Exception):
    def __init__(self, offset: int, reason: str) -> None:
        super().__init__(reason)
        self.offset = offset
        self.reason = reason


@dataclass
class _File:
    """One .mcap file's index: its channels, schemas, intact chunk offsets and damage (if any)."""

    path: Path
    size: int
    header: Optional[Header] = None
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    counts: dict[int, int] = field(default_factory=dict)
    chunk_offsets: list[int] = field(default_factory=list)   # top-level Chunk records, intact
    loose_offsets: list[int] = field(default_factory=list)   # top-level Message records
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    has_message_indexes: bool = False
    damage: Optional[Damage] = None


def _read_at(f: io.BufferedReader, offset: int, size: int, file_size: int) -> tuple[int, bytes]:
    """The record at ``offset``: (opcode, payload); _Damaged if it runs past the end."""
    if offset + _RECORD_HEAD > file_size:
        raise _Damaged(offset, f"record header cut off ({file_size - offset} of {_RECORD_HEAD} bytes): "
                               "file truncated")
    f.seek(offset)
    opcode, length = struct.unpack("<BQ", f.read(_RECORD_HEAD))
    if offset + _RECORD_HEAD + length > file_size:
        raise _Damaged(offset, f"{_opname(opcode)} record of {length} bytes runs past the end of the file: "
                               "file truncated")
    return opcode, f.read(length)


def _opname(opcode: int) -> str:
    try:
        return Opcode(opcode).name
    except ValueError:
        return f"opcode 0x{opcode:02x}"


def _parse(opcode: int, payload: bytes, offset: int) -> Any:
    stream = ReadDataStream(io.BytesIO(payload))
    readers: dict[int, Callable[[], Any]] = {
        Opcode.HEADER: lambda: Header.read(stream), Opcode.SCHEMA: lambda: Schema.read(stream),
        Opcode.CHANNEL: lambda: Channel.read(stream), Opcode.CHUNK: lambda: Chunk.read(stream),
        Opcode.MESSAGE: lambda: Message.read(stream, len(payload)),
        Opcode.METADATA: lambda: Metadata.read(stream), Opcode.FOOTER: lambda: Footer.read(stream),
        Opcode.STATISTICS: lambda: Statistics.read(stream)}
    reader = readers.get(opcode)
    if reader is None:
        return None
    try:
        return reader()
    except (McapError, struct.error, UnicodeDecodeError, ValueError) as exc:
        raise _Damaged(offset, f"{_opname(opcode)} record is malformed ({exc or type(exc).__name__})") from None


def _chunk_records(chunk: Chunk, offset: int) -> list[Any]:
    """The records inside a chunk, checked against its CRC; _Damaged if it does not decode."""
    try:
        return breakup_chunk(chunk, validate_crc=True)
    except (McapError, struct.error, UnicodeDecodeError, ValueError, RuntimeError) as exc:
        raise _Damaged(offset, f"chunk does not decode ({exc}): file corrupt") from None
    except Exception as exc:  # zstd/lz4 raise their own error types on corrupt input
        raise _Damaged(offset, f"chunk does not decompress ({type(exc).__name__}: {exc}): file corrupt") from None


def _index_file(path: Path, *, recover: bool) -> _File:
    """Walk the file's records once, indexing chunks, schemas, channels and message counts."""
    size = path.stat().st_size
    idx = _File(path=path, size=size)
    with open(path, "rb") as f:
        if f.read(MAGIC_SIZE) != MAGIC:
            raise RecordingError(f"{path}: at byte 0: not an MCAP file (bad magic)")
        offset = MAGIC_SIZE
        try:
            while True:
                opcode, payload = _read_at(f, offset, size, size)
                record = _parse(opcode, payload, offset)
                _add_record(idx, record, opcode, offset)
                offset += _RECORD_HEAD + len(payload)
                if isinstance(record, Footer):
                    f.seek(offset)
                    if f.read(MAGIC_SIZE) != MAGIC:
                        raise _Damaged(offset, "no closing magic after the footer: file truncated")
                    break
        except _Damaged as exc:
            idx.damage = Damage(path, exc.offset, size, exc.reason)
    if idx.damage is not None and not recover:
        raise RecordingError(f"{idx.damage}; open it with recovery (BagReader(..., recover=True), "
                             "`rabbit report --recover`) to read the intact part")
    return idx


def _add_record(idx: _File, record: Any, opcode: int, offset: int) -> None:
    if isinstance(record, Header):
        idx.header = record
    elif isinstance(record, Chunk):
        inner = _chunk_records(record, offset)
        for r in inner:
            _add_inner(idx, r)
        idx.chunk_offsets.append(offset)
    elif opcode == Opcode.MESSAGE_INDEX:
        idx.has_message_indexes = True
    elif isinstance(record, Metadata):
        idx.metadata[record.name] = dict(record.metadata)
    else:
        _add_inner(idx, record)
        if isinstance(record, Message):
            idx.loose_offsets.append(offset)


def _add_inner(idx: _File, record: Any) -> None:
    if isinstance(record, Schema):
        idx.schemas[record.id] = record
    elif isinstance(record, Channel):
        idx.channels[record.id] = record
    elif isinstance(record, Message):
        idx.counts[record.channel_id] = idx.counts.get(record.channel_id, 0) + 1


def _bag_files(path: Path) -> list[Path]:
    """The .mcap files of a bare file or a rosbag2 directory, in recording order."""
    if not path.exists():
        raise RecordingError(f"{path}: no such file or directory")
    if path.is_file():
        return [path]
    meta = path / "metadata.yaml"
    if meta.is_file():
        try:
            info = yaml.safe_load(meta.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
            rel = info["relative_file_paths"]
        except (yaml.YAMLError, KeyError, TypeError) as exc:
            raise RecordingError(f"{meta}: not rosbag2 metadata ({exc})") from None
        if info.get("storage_identifier", "mcap") != "mcap":
            raise RecordingError(f"{meta}: storage {info.get('storage_identifier')!r} is not mcap")
        return [path / Path(r).name if not (path / r).exists() else path / r for r in rel]
    files = sorted(path.glob("*.mcap"))
    if not files:
        raise RecordingError(f"{path}: a directory with neither metadata.yaml nor .mcap files")
    return files


class BagReader:
    """An opened recording. ``topics``, ``messages()``, ``decoded()``; ``damage`` after recovery.

    Raises:
        RecordingError: missing path, not MCAP, truncated or corrupt (unless ``recover``).
    """

    def __init__(self, path: str | os.PathLike[str], *, recover: bool = False) -> None:
        self.path = Path(path)
        self.recover = recover
        self._files = [_index_file(p, recover=recover) for p in _bag_files(self.path)]
        self._decoders: dict[str, Optional[Callable[[bytes], Any]]] = {}
        self.skipped_topics: dict[str, str] = {}
        self._topics = self._collect_topics()

    # ---- what is in it ------------------------------------------------------------
    @property
    def damage(self) -> list[Damage]:
        """Where each damaged file stops being readable (empty for an intact recording)."""
        return [f.damage for f in self._files if f.damage is not None]

    @property
    def profile(self) -> str:
        return self._files[0].header.profile if self._files[0].header else ""

    @property
    def library(self) -> str:
        return self._files[0].header.library if self._files[0].header else ""

    @property
    def has_message_indexes(self) -> bool:
        return all(f.has_message_indexes for f in self._files)

    @property
    def chunk_count(self) -> int:
        return sum(len(f.chunk_offsets) for f in self._files)

    @property
    def rosbag2_metadata(self) -> Optional[dict[str, Any]]:
        """The ``rosbag2`` metadata record's ``serialized_metadata``, parsed (None if absent)."""
        for f in self._files:
            text = f.metadata.get("rosbag2", {}).get("serialized_metadata")
            if text:
                return yaml.safe_load(text)
        return None

    @property
    def metadata(self) -> dict[str, dict[str, str]]:
        """Every MCAP metadata record by name (``rosbag2`` included); the first file's wins."""
        out: dict[str, dict[str, str]] = {}
        for f in self._files:
            for name, data in f.metadata.items():
                out.setdefault(name, dict(data))
        return out

    @property
    def topics(self) -> Mapping[str, TopicInfo]:
        return dict(self._topics)

    @property
    def message_count(self) -> int:
        return sum(t.message_count for t in self._topics.values())

    def _collect_topics(self) -> dict[str, TopicInfo]:
        out: dict[str, TopicInfo] = {}
        for f in self._files:
            for cid, ch in f.channels.items():
                schema = f.schemas.get(ch.schema_id)
                prev = out.get(ch.topic)
                qos_text = ch.metadata.get("offered_qos_profiles", "")
                try:
                    qos = tuple(parse_qos_profiles(qos_text, f"{f.path} topic {ch.topic} offered_qos_profiles"))
                except RecordingError as exc:
                    log.warning("%s", exc)
                    qos = ()
                out[ch.topic] = TopicInfo(
                    name=ch.topic, type_name=schema.name if schema else "",
                    message_count=(prev.message_count if prev else 0) + f.counts.get(cid, 0),
                    message_encoding=ch.message_encoding, qos_profiles=qos,
                    type_hash=ch.metadata.get("topic_type_hash", ""),
                    schema_encoding=schema.encoding if schema else "",
                    schema_text=schema.data.decode("utf-8", "replace") if schema else "")
        return out

    # ---- messages -----------------------------------------------------------------
    def messages(self, topics: Optional[Iterable[str]] = None) -> Iterator[BagMessage]:
        """Messages in file order (log-time order for this project's recordings)."""
        wanted = set(topics) if topics is not None else None
        for f in self._files:
            yield from self._file_messages(f, wanted)

    def _file_messages(self, f: _File, wanted: Optional[set[str]]) -> Iterator[BagMessage]:
        offsets = sorted([(o, True) for o in f.chunk_offsets] + [(o, False) for o in f.loose_offsets])
        channels = dict(f.channels)
        with open(f.path, "rb") as fh:
            for offset, is_chunk in offsets:
                try:
                    opcode, payload = _read_at(fh, offset, f.size, f.size)
                    record = _parse(opcode, payload, offset)
                    inner = _chunk_records(record, offset) if is_chunk else [record]
                except _Damaged as exc:  # the file changed since it was indexed
                    raise RecordingError(str(Damage(f.path, exc.offset, f.size, exc.reason))) from None
                for r in inner:
                    if isinstance(r, Channel):
                        channels[r.id] = r
                    elif isinstance(r, Message):
                        ch = channels.get(r.channel_id)
                        if ch is None:
                            raise RecordingError(f"{f.path}: at byte {offset}: message on unknown channel "
                                                 f"{r.channel_id}: file corrupt")
                        if wanted is None or ch.topic in wanted:
                            yield BagMessage(ch.topic, r.log_time, r.publish_time, r.data, r.sequence)

    def decoder(self, topic: str) -> Optional[Callable[[bytes], Any]]:
        """A CDR decoder for ``topic`` built from its embedded schema; None (and a warning) if none."""
        if topic in self._decoders:
            return self._decoders[topic]
        info = self._topics.get(topic)
        if info is None:
            raise RecordingError(f"{self.path}: no topic {topic} (recorded: {', '.join(sorted(self._topics))})")
        self._decoders[topic] = fn = _make_decoder(info)
        if fn is None:
            reason = (f"type {info.type_name or '?'} has no ros2msg schema (encoding "
                      f"{info.schema_encoding or 'none'}, messages {info.message_encoding})")
            self.skipped_topics[topic] = reason
            log.warning("%s: topic %s skipped: %s", self.path, topic, reason)
        return fn

    def decoded(self, topics: Optional[Iterable[str]] = None) -> Iterator[tuple[BagMessage, Any]]:
        """(message, decoded object) pairs; topics of undecodable types are skipped with a warning."""
        names = list(topics) if topics is not None else list(self._topics)
        usable = {t for t in names if t in self._topics and self.decoder(t) is not None}
        for m in self.messages(usable):
            fn = self._decoders[m.topic]
            try:
                yield m, fn(m.data)  # type: ignore[misc]
            except Exception as exc:  # mcap_ros2 raises plain errors on bad CDR
                raise RecordingError(f"{self.path}: topic {m.topic}, message at log time {m.log_time_ns} ns "
                                     f"does not decode with its schema {self._topics[m.topic].type_name} "
                                     f"({type(exc).__name__}: {exc})") from None


def _make_decoder(info: TopicInfo) -> Optional[Callable[[bytes], Any]]:
    if info.schema_encoding != ROS2MSG or info.message_encoding != "cdr" or not info.type_name:
        return None
    try:
        from mcap_ros2._dynamic import generate_dynamic
    except ImportError:
        raise RecordingError("decoding recordings needs the mcap-ros2-support package "
                             "(pip name mcap-ros2-support) in the environment") from None
    try:
        types = generate_dynamic(info.type_name, info.schema_text)
    except Exception as exc:  # the vendored msg parser raises assorted errors on a bad text
        log.warning("topic %s: schema %s does not parse (%s)", info.name, info.type_name, exc)
        return None
    return types.get(info.type_name)


__all__ = ["BagReader", "BagMessage", "TopicInfo", "Damage", "MAGIC"]
