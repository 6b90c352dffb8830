"""Write MCAP files in rosbag2's layout (Jazzy, rosbag2_storage_mcap), so ROS tools read them.

Layout (each point as rosbag2_storage_mcap/src/mcap_storage.cpp writes it):
- header profile ``ros2``;
- one schema per type, named ``pkg/msg/Type``, encoding ``ros2msg``, data = the full
  definition text (``schema.message_definition``);
- one channel per topic, message encoding ``cdr``, metadata ``offered_qos_profiles``
  (``qos.dump_qos_profiles``: the YAML text, a string) and ``topic_type_hash`` (RIHS01);
- message log time = receive time, publish time = send time, both in ns;
- chunked, with message indexes, chunk indexes, statistics and summary offsets;
- at close, a metadata record ``rosbag2`` whose ``serialized_metadata`` is the bag's
  metadata (version 9), as rosbag2's writer adds through ``update_metadata``
  (rosbag2_storage/yaml.hpp ``convert<BagMetadata>::encode``): in version 9 each
  topic's ``offered_qos_profiles`` there is a YAML *sequence of maps* (qos.cpp
  ``convert<std::vector<rclcpp::QoS>>::encode``), not the channel's string.

Differences, chosen: the output is one bare ``.mcap`` file (``ros2 bag info FILE`` and
``ros2 bag play FILE`` open a bare file through the storage plugin, no metadata.yaml
needed); chunks are zstd-compressed by default (rosbag2's default is uncompressed;
``compression="none"`` gives that) and carry CRCs; the header's library string names
this writer; each schema and channel record is also written once outside the chunks,
right when its topic is added (valid MCAP: repeated records are identical), so a file
whose first chunk is damaged and that has no summary still names every topic. A chunk
is closed at least every ``flush_period_s`` of the caller's monotonic clock, so a
killed process loses at most that much.
"""
from __future__ import annotations

import os
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO, Iterable, Mapping, Optional, Sequence, Union

import yaml
from mcap.data_stream import RecordBuilder
from mcap.records import Channel, MessageIndex, Schema
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, IndexType, Writer

from rabbit_control.errors import RecordingError
from rabbit_control.recording.qos import QosProfile, dump_qos_profiles
from rabbit_control.recording.schema import (MessageDefinition, canonical_type_name,
                                             message_definition, type_hash)

PROFILE = "ros2"
MESSAGE_ENCODING = "cdr"
LIBRARY = f"rabbit_control.recording; {LIBRARY_IDENTIFIER}"
METADATA_VERSION = 9  # rosbag2 Jazzy BagMetadata::version
DEFAULT_CHUNK_SIZE = 768 * 1024  # bytes; libmcap's default chunk size, used by rosbag2
# rosbag2's starting time before any message (SequentialWriter::init_metadata:
# time_point(nanoseconds::max())), kept in the metadata of a bag that has none.
NO_MESSAGE_START_NS = 2**63 - 1
_COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}

QosLike = Union[QosProfile, Sequence[QosProfile], Any, None]

# A Message record's head (mcap records.Message.write): opcode, record length, channel id,
# sequence, log time, publish time; then the data. Packed in one call by ``BagWriter.append``.
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")
_MESSAGE_OPCODE = 0x05


class ChannelHandle:
    """One topic's channel, as ``BagWriter.append`` takes it (``BagWriter.channel(topic)``)."""

    __slots__ = ("topic", "id", "count")

    def __init__(self, topic: str, channel_id: int):
        self.topic = topic
        self.id = channel_id
        self.count = 0


@dataclass(frozen=True)
class TopicSpec:
    """A topic as written: name, ``pkg/msg/Type``, offered QoS, type hash."""

    name: str
    type_name: str
    qos_profiles: tuple[QosProfile, ...]
    type_hash: str
    channel_id: int


def _as_profiles(qos: QosLike) -> tuple[QosProfile, ...]:
    if qos is None:
        return (QosProfile.offered(),)
    if isinstance(qos, QosProfile):
        return (qos,)
    if isinstance(qos, (list, tuple)):
        return tuple(q if isinstance(q, QosProfile) else QosProfile.from_rclpy(q) for q in qos)
    return (QosProfile.from_rclpy(qos),)


class BagWriter:
    """An MCAP recording being written; ``close()`` (or the context manager) completes it.

    Raises:
        RecordingError: bad options, unknown topic, bad times, or an I/O failure.
    """

    def __init__(self, path: str | os.PathLike[str], *, chunk_size: int = DEFAULT_CHUNK_SIZE,
                 flush_period_s: float = 1.0, compression: str = "zstd",
                 ros_distro: str = "jazzy", custom_data: Optional[Mapping[str, str]] = None) -> None:
        self.path = Path(path)
        if self.path.suffix != ".mcap":
            raise RecordingError(f"{self.path}: a recording's file name must end in .mcap")
        if compression not in _COMPRESSION:
            raise RecordingError(f"compression {compression!r}: choose one of {', '.join(_COMPRESSION)}")
        if chunk_size <= 0 or not flush_period_s > 0:
            raise RecordingError(f"chunk_size ({chunk_size} B) and flush_period_s ({flush_period_s} s) "
                                 "must be positive")
        self.flush_period_s = float(flush_period_s)
        self._ros_distro = ros_distro
        self._custom_data = dict(custom_data or {})
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._stream: BinaryIO = open(self.path, "wb")
        except OSError as exc:
            raise RecordingError(f"{self.path}: cannot create the recording ({exc.strerror})") from None
        self._writer = Writer(self._stream, chunk_size=chunk_size, compression=_COMPRESSION[compression],
                              index_types=IndexType.ALL, use_chunking=True, enable_crcs=True)
        self._writer.start(profile=PROFILE, library=LIBRARY)
        self._stream.flush()
        self._topics: dict[str, TopicSpec] = {}
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, ChannelHandle] = {}
        # The hot path (append) writes Message records straight into the chunk in progress of
        # mcap's Writer, byte for byte what Writer.add_message writes, and keeps its chunk
        # index and statistics as add_message does; without those internals (another mcap
        # version) append goes through add_message.
        self._chunk = getattr(self._writer, "_Writer__chunk_builder", None)
        self._stats = getattr(self._writer, "_Writer__statistics", None)
        self._finalize = getattr(self._writer, "_Writer__finalize_chunk", None)
        self._chunk_size = chunk_size
        if not (self._chunk is not None and self._stats is not None and self._finalize is not None
                and hasattr(getattr(self._chunk, "record_writer", None), "_buffer")):
            self._chunk = None
        self._first_log_ns: Optional[int] = None
        self._last_log_ns: Optional[int] = None
        self._last_flush_s: Optional[float] = None
        self._closed = False

    # ---- topics -------------------------------------------------------------------
    def add_topic(self, name: str, type_name: str, qos_profile: QosLike = None, *,
                  definition: Optional[MessageDefinition] = None,
                  topic_type_hash: Optional[str] = None) -> TopicSpec:
        """Declare a topic (schema + channel). Definition and hash default to the installed type's."""
        self._check_open()
        if not name.startswith("/"):
            raise RecordingError(f"topic {name!r}: a recorded topic name must be absolute (start with /)")
        type_name = canonical_type_name(type_name)
        if name in self._topics:
            spec = self._topics[name]
            if spec.type_name != type_name:
                raise RecordingError(f"topic {name}: already recorded as {spec.type_name}, not {type_name}")
            return spec
        definition = definition or message_definition(type_name)
        profiles = _as_profiles(qos_profile)
        thash = topic_type_hash if topic_type_hash is not None else type_hash(type_name)
        schema_id = self._schemas.get(type_name)
        top_level = RecordBuilder()
        if schema_id is None:
            data = definition.text.encode("utf-8")
            schema_id = self._writer.register_schema(type_name, definition.encoding, data)
            self._schemas[type_name] = schema_id
            Schema(id=schema_id, name=type_name, encoding=definition.encoding, data=data).write(top_level)
        channel_meta = {"offered_qos_profiles": dump_qos_profiles(profiles), "topic_type_hash": thash}
        channel_id = self._writer.register_channel(name, MESSAGE_ENCODING, schema_id, channel_meta)
        Channel(id=channel_id, topic=name, message_encoding=MESSAGE_ENCODING, schema_id=schema_id,
                metadata=channel_meta).write(top_level)
        try:
            # The Writer has nothing buffered between its calls (the chunk in progress is its
            # own): these bytes go between two of its records, and it takes offsets from tell().
            self._stream.write(top_level.end())
            self._stream.flush()
        except OSError as exc:
            raise RecordingError(f"{self.path}: writing topic {name} failed ({exc.strerror})") from None
        spec = TopicSpec(name, type_name, profiles, thash, channel_id)
        self._topics[name] = spec
        self._channels[name] = ChannelHandle(name, channel_id)
        return spec

    def channel(self, topic: str) -> ChannelHandle:
        """The handle ``append`` takes for a topic added with ``add_topic``."""
        try:
            return self._channels[topic]
        except KeyError:
            raise RecordingError(f"topic {topic}: not added (known: {', '.join(self._topics) or 'none'})") from None

    @property
    def topics(self) -> Mapping[str, TopicSpec]:
        return dict(self._topics)

    @property
    def counts(self) -> Mapping[str, int]:
        """Messages written so far, per topic."""
        return {t: h.count for t, h in self._channels.items()}

    # ---- messages -----------------------------------------------------------------
    def write(self, topic: str, cdr_bytes: bytes, log_time_ns: int, publish_time_ns: int, *,
              now_s: Optional[float] = None, sequence: Optional[int] = None) -> None:
        """Append one CDR-serialised message. ``now_s``: the caller's monotonic clock [s]; when
        given, the chunk in progress is closed once ``flush_period_s`` has passed since the last.
        ``sequence``: the MCAP sequence number (default: this topic's message count)."""
        self._check_open()
        spec = self._topics.get(topic)
        if spec is None:
            raise RecordingError(f"topic {topic}: write before add_topic (known: {', '.join(self._topics) or 'none'})")
        for what, t in (("log_time_ns", log_time_ns), ("publish_time_ns", publish_time_ns)):
            if isinstance(t, bool) or not isinstance(t, int) or not 0 <= t < 2**64:
                raise RecordingError(f"topic {topic}: {what} must be an integer in [0, 2^64) ns, got {t!r}")
        if not isinstance(cdr_bytes, (bytes, bytearray, memoryview)):
            raise RecordingError(f"topic {topic}: message data must be bytes (CDR), got {type(cdr_bytes).__name__}")
        if sequence is not None and (isinstance(sequence, bool) or not isinstance(sequence, int)
                                     or not 0 <= sequence < 2**32):
            raise RecordingError(f"topic {topic}: sequence must be an integer in [0, 2^32), got {sequence!r}")
        self.append(self._channels[topic], bytes(cdr_bytes), log_time_ns, publish_time_ns, sequence)
        if now_s is not None:
            self.flush_if_due(now_s)

    def append(self, ch: ChannelHandle, data: bytes, log_time_ns: int, publish_time_ns: int,
               sequence: Optional[int] = None) -> None:
        """The hot path of ``write``, unchecked: ``ch`` from ``channel()``, ``data`` bytes, both times
        integers in [0, 2^64) ns. The same bytes as ``write``; no flush by time (call
        ``flush_if_due``). A recorder's per-message cost is mostly here (rt_bench)."""
        ch.count += 1
        seq = ch.count if sequence is None else sequence
        cb = self._chunk
        if cb is None or self._closed:
            self._check_open()
            try:
                self._writer.add_message(ch.id, log_time=log_time_ns, data=data, publish_time=publish_time_ns,
                                         sequence=seq)
            except OSError as exc:
                raise RecordingError(f"{self.path}: write failed on {ch.topic} ({exc.strerror})") from None
        else:
            # mcap Writer.add_message + ChunkBuilder.add_message + Message.write, inlined
            st = self._stats
            if st.message_count == 0:
                st.message_start_time = log_time_ns
            elif log_time_ns < st.message_start_time:
                st.message_start_time = log_time_ns
            if log_time_ns > st.message_end_time:
                st.message_end_time = log_time_ns
            st.channel_message_counts[ch.id] += 1
            st.message_count += 1
            if cb.num_messages == 0:
                cb.message_start_time = log_time_ns
            elif log_time_ns < cb.message_start_time:
                cb.message_start_time = log_time_ns
            if log_time_ns > cb.message_end_time:
                cb.message_end_time = log_time_ns
            buf = cb.record_writer._buffer
            offset = buf.tell()
            index = cb.message_indices.get(ch.id)
            if not index:
                index = cb.message_indices[ch.id] = MessageIndex(channel_id=ch.id, records=[])
            index.records.append((log_time_ns, offset))
            cb.num_messages += 1
            buf.write(_MESSAGE_HEAD.pack(_MESSAGE_OPCODE, 22 + len(data), ch.id, seq, log_time_ns, publish_time_ns))
            buf.write(data)
            if buf.tell() > self._chunk_size:
                try:
                    self._finalize()
                except OSError as exc:
                    raise RecordingError(f"{self.path}: write failed on {ch.topic} ({exc.strerror})") from None
        if self._first_log_ns is None:
            self._first_log_ns = self._last_log_ns = log_time_ns
        elif log_time_ns < self._first_log_ns:
            self._first_log_ns = log_time_ns
        elif log_time_ns > self._last_log_ns:
            self._last_log_ns = log_time_ns

    def flush_if_due(self, now_s: float) -> bool:
        """Close the chunk in progress if ``flush_period_s`` has passed on the caller's clock [s]."""
        if self._last_flush_s is None:
            self._last_flush_s = now_s
            return False
        if now_s - self._last_flush_s < self.flush_period_s:
            return False
        self.flush()
        self._last_flush_s = now_s
        return True

    def flush(self) -> None:
        """Close the chunk in progress (with its message indexes) and hand it to the OS."""
        self._check_open()
        try:
            self._writer.flush()
        except OSError as exc:
            raise RecordingError(f"{self.path}: flush failed ({exc.strerror})") from None

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """Write an MCAP metadata record now (outside any chunk) and hand it to the OS, so it
        survives a killed writer; ``BagReader.metadata[name]`` reads it back. ``rosbag2`` is
        the name of the record ``close()`` writes, and is refused here."""
        self._check_open()
        if not name or name == "rosbag2":
            raise RecordingError(f"{self.path}: metadata record name {name!r}: give a non-empty name other "
                                 "than 'rosbag2' (written at close)")
        bad = [k for k, v in data.items() if not isinstance(k, str) or not isinstance(v, str)]
        if bad:
            raise RecordingError(f"{self.path}: metadata record {name!r}: keys and values must be strings "
                                 f"({', '.join(map(repr, bad))} is not)")
        try:
            self._writer.add_metadata(name, dict(data))
            self._stream.flush()
        except OSError as exc:
            raise RecordingError(f"{self.path}: writing metadata {name!r} failed ({exc.strerror})") from None

    def add_attachment(self, name: str, media_type: str, data: bytes, *, log_time_ns: int = 0,
                       create_time_ns: int = 0) -> None:
        """Write an MCAP attachment record now (outside any chunk)."""
        self._check_open()
        try:
            self._writer.add_attachment(create_time=create_time_ns, log_time=log_time_ns, name=name,
                                        media_type=media_type, data=bytes(data))
            self._stream.flush()
        except OSError as exc:
            raise RecordingError(f"{self.path}: writing attachment {name!r} failed ({exc.strerror})") from None

    # ---- completion ---------------------------------------------------------------
    def bag_metadata(self) -> dict[str, Any]:
        """rosbag2's BagMetadata (version 9) for what has been written, with rosbag2's keys in
        rosbag2's order (rosbag2_storage/yaml.hpp, convert<BagMetadata>::encode) and, per topic,
        ``offered_qos_profiles`` as a list of QoS maps (qos.cpp, convert<rclcpp::QoS>::encode)."""
        empty = self._first_log_ns is None
        start = NO_MESSAGE_START_NS if empty else self._first_log_ns
        duration = 0 if empty else (self._last_log_ns or 0) - start
        counts = self.counts
        total = sum(counts.values())
        topics = [{"topic_metadata": {"name": s.name, "type": s.type_name,
                                      "serialization_format": MESSAGE_ENCODING,
                                      "offered_qos_profiles": [p.to_dict() for p in s.qos_profiles],
                                      "type_description_hash": s.type_hash},
                   "message_count": counts[s.name]} for s in self._topics.values()]
        return {"version": METADATA_VERSION, "storage_identifier": "mcap",
                "duration": {"nanoseconds": duration},
                "starting_time": {"nanoseconds_since_epoch": start},
                "message_count": total, "topics_with_message_count": topics,
                "compression_format": "", "compression_mode": "",
                "relative_file_paths": [self.path.name],
                "files": [{"path": self.path.name, "starting_time": {"nanoseconds_since_epoch": start},
                           "duration": {"nanoseconds": duration}, "message_count": total}],
                "custom_data": self._custom_data or None, "ros_distro": self._ros_distro}

    def close(self) -> None:
        """Write the last chunk, the ``rosbag2`` metadata record, the summary and the footer."""
        if self._closed:
            return
        try:
            self._writer.flush()
            serialized = yaml.safe_dump(self.bag_metadata(), sort_keys=False, default_flow_style=False)
            self._writer.add_metadata("rosbag2", {"serialized_metadata": serialized})
            self._writer.finish()
            self._stream.close()
        except OSError as exc:
            raise RecordingError(f"{self.path}: closing failed ({exc.strerror})") from None
        finally:
            self._closed = True

    def _check_open(self) -> None:
        if self._closed:
            raise RecordingError(f"{self.path}: the recording is closed")

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def write_messages(path: str | os.PathLike[str], topics: Mapping[str, str],
                   messages: Iterable[tuple[str, bytes, int, int]], **options: Any) -> Mapping[str, int]:
    """Convenience: record ``(topic, cdr, log_ns, publish_ns)`` tuples on ``{topic: type}``; counts."""
    with BagWriter(path, **options) as w:
        for name, type_name in topics.items():
            w.add_topic(name, type_name)
        for topic, data, log_ns, pub_ns in messages:
            w.write(topic, data, log_ns, pub_ns)
        return w.counts


__all__ = ["BagWriter", "ChannelHandle", "TopicSpec", "write_messages", "PROFILE", "MESSAGE_ENCODING", "LIBRARY",
           "METADATA_VERSION", "DEFAULT_CHUNK_SIZE", "NO_MESSAGE_START_NS"]
