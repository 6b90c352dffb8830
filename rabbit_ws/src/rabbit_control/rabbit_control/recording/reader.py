"""Read recordings: a bare ``.mcap`` file or a rosbag2 directory (metadata.yaml + .mcap files).

Messages are decoded from the schemas embedded in the file (``mcap_ros2``), so a bag can
be read without the workspace that produced it.

Every record of the file is checked when it is opened: lengths, the records inside each
chunk, chunk CRCs and decompression, the summary section (its CRC, or every record of it
when there is none). A file that is truncated or corrupt raises RecordingError naming
the file and the byte offset. With ``recover=True`` the reader keeps every intact chunk
instead, before and after each damaged span: it goes on at the end of the damaged
record when its length is intact, else at the next chunk the summary's indexes list,
else at the next offset where a record validates (a chunk: header, decompression, CRC,
inner records). Each damaged span is a ``Damage``: its byte range and reason, the chunks
known to be lost (from the summary's chunk index, the damaged chunk's own header, the
message indexes that follow it) and, per topic, how many messages, which log times and
which cycles (the ``cycle`` field, or the header stamp, of the intact messages on each
side) were lost. Messages whose Channel record was lost are reported, not dropped
silently.

A topic whose type cannot be decoded (no ``ros2msg`` schema, a schema that does not
parse) is skipped by the decoding iterators with an ``UnknownTypeWarning`` naming the
topic and the type; its raw bytes are still read by ``messages()``.
"""
from __future__ import annotations

import hashlib
import mmap
import os
import re
import struct
import warnings
import zlib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping, Optional

import yaml
from mcap.opcode import Opcode
from mcap.records import Attachment, Channel, Header, Message, Schema

from rabbit_control.errors import RecordingError
from rabbit_control.recording.qos import QosProfile, parse_qos_profiles
from rabbit_control.recording.schema import ROS2MSG

MAGIC = bytes((137, 77, 67, 65, 80, 48, 13, 10))
MAGIC_SIZE = len(MAGIC)
_HEAD = 9                      # opcode (1 B) + length (8 B)
_FOOTER_PAYLOAD = 8 + 8 + 4    # summary_start, summary_offset_start, summary_crc

_DATA_RECORDS = {Opcode.HEADER, Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE, Opcode.CHUNK,
                 Opcode.MESSAGE_INDEX, Opcode.ATTACHMENT, Opcode.METADATA, Opcode.DATA_END}
_SUMMARY_ONLY = {Opcode.CHUNK_INDEX, Opcode.ATTACHMENT_INDEX, Opcode.METADATA_INDEX, Opcode.STATISTICS,
                 Opcode.SUMMARY_OFFSET, Opcode.FOOTER}
_SUMMARY_RECORDS = _SUMMARY_ONLY | {Opcode.SCHEMA, Opcode.CHANNEL}
_PRIVATE = 0x80  # opcodes 0x80-0xFF: private records, skipped (MCAP spec)
# Where reading may go on after damage, found by scanning: records that validate strongly.
_RESUME_OPCODES = (Opcode.CHUNK, Opcode.METADATA, Opcode.ATTACHMENT, Opcode.DATA_END, Opcode.MESSAGE_INDEX)
_LOOSE_OPCODES = (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE)  # only in unchunked files


class RecordingWarning(UserWarning):
    """Something in a recording is read around (an unreadable QoS string, a skipped topic)."""


class UnknownTypeWarning(RecordingWarning):
    """A topic's messages cannot be decoded (no ros2msg schema, or one that does not parse)."""


# ==== what a recording holds ===========================================================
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
    """One recorded message: CDR bytes and its receive (log) and send (publish) times [ns].
    ``file`` and ``offset``: where it was read (the chunk holding it, or the message record)."""

    topic: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes
    sequence: int = 0
    file: Optional[Path] = field(default=None, compare=False)
    offset: int = field(default=-1, compare=False)


# ==== what was lost ====================================================================
def _s(ns: Optional[int]) -> str:
    return "?" if ns is None else f"{ns / 1e9:.3f}"


def _n(count: int, what: str = "message") -> str:
    return f"{count} {what}" + ("" if count == 1 else "s")


def _between(what: str, a: Optional[int], b: Optional[int]) -> str:
    """'log time between 1.000 and 2.000 s' / 'after 1.000 s' / 'before 2.000 s' (ns in)."""
    if b is None:
        return f"{what} after {_s(a)} s"
    if a is None:
        return f"{what} before {_s(b)} s"
    return f"{what} between {_s(a)} and {_s(b)} s"


def _range(a: Any, b: Any, fmt: Callable[[Any], str] = str) -> str:
    if a is None and b is None:
        return "?"
    if b is None:
        return f"from {fmt(a)} on"
    if a is None:
        return f"up to {fmt(b)}"
    return fmt(a) if a == b else f"{fmt(a)}-{fmt(b)}"


@dataclass(frozen=True)
class LostChunk:
    """A chunk that could not be read: where, its log-time range, what its indexes say."""

    offset: int
    length: Optional[int] = None            # whole record [B], if known
    first_log_ns: Optional[int] = None
    last_log_ns: Optional[int] = None
    source: str = ""                        # "summary chunk index" / "chunk header"
    indexed: bool = False                   # its message indexes were read


@dataclass(frozen=True)
class TopicLoss:
    """What one topic lost in a damaged span.

    ``messages``, ``first_log_ns``, ``last_log_ns``: from the lost chunks' message indexes
    (None when they could not be read). ``prev_*`` / ``next_*``: the topic's last intact
    message before the span and first one after it (log time, cycle field, header stamp);
    the lost cycles are the ones strictly between."""

    topic: str
    messages: Optional[int] = None
    first_log_ns: Optional[int] = None
    last_log_ns: Optional[int] = None
    prev_log_ns: Optional[int] = None
    next_log_ns: Optional[int] = None
    prev_cycle: Optional[int] = None
    next_cycle: Optional[int] = None
    prev_stamp_ns: Optional[int] = None
    next_stamp_ns: Optional[int] = None

    @property
    def cycles(self) -> Optional[tuple[Optional[int], Optional[int]]]:
        """(first, last) lost cycle, inclusive; None for an open end; None if not known."""
        if self.prev_cycle is None and self.next_cycle is None:
            return None
        first = None if self.prev_cycle is None else self.prev_cycle + 1
        last = None if self.next_cycle is None else self.next_cycle - 1
        if first is not None and last is not None and last < first:
            return None
        return first, last

    def __str__(self) -> str:
        parts = []
        if self.messages is not None:
            parts.append(_n(self.messages))
        if self.first_log_ns is not None:
            parts.append(f"log time {_range(self.first_log_ns, self.last_log_ns, _s)} s")
        elif self.prev_log_ns is not None or self.next_log_ns is not None:
            parts.append(_between("log time", self.prev_log_ns, self.next_log_ns))
        c = self.cycles
        if c is not None:
            parts.append(f"cycles {_range(c[0], c[1])}")
        elif self.prev_stamp_ns is not None or self.next_stamp_ns is not None:
            parts.append(_between("stamps", self.prev_stamp_ns, self.next_stamp_ns))
        return f"{self.topic}: " + (", ".join(parts) if parts else "extent unknown")


@dataclass(frozen=True)
class Damage:
    """A damaged span of one file: where it starts, why, where reading went on, what was lost.

    ``resumed_at`` is None when nothing after ``offset`` could be read (e.g. a truncated
    file). ``in_summary``: only the summary section or an index was damaged, the messages
    were all read from the data section. ``orphans``: messages read intact whose Channel
    record was lost (topic unknown), by channel id: (count, first log time, last log time).
    """

    file: Path
    offset: int
    file_size: int
    reason: str
    resumed_at: Optional[int] = None
    chunks: tuple[LostChunk, ...] = ()
    topics: tuple[TopicLoss, ...] = ()
    in_summary: bool = False
    orphans: tuple[tuple[int, int, int, int], ...] = ()
    no_message_lost: bool = False
    lost_records: tuple[str, ...] = ()

    @property
    def lost_bytes(self) -> int:
        return (self.file_size if self.resumed_at is None else self.resumed_at) - self.offset

    @property
    def messages_lost(self) -> Optional[int]:
        """Messages lost in this span (None if not known: no message index of a lost chunk)."""
        orphans = sum(o[1] for o in self.orphans)
        if self.no_message_lost:
            return orphans
        if not self.chunks or any(t.messages is None for t in self.topics):
            return None
        return sum(t.messages or 0 for t in self.topics) + orphans

    @property
    def log_range_ns(self) -> tuple[Optional[int], Optional[int]]:
        """The lost log-time range: exact from the lost chunks, else the neighbours' bounds."""
        firsts = [c.first_log_ns for c in self.chunks if c.first_log_ns is not None]
        lasts = [c.last_log_ns for c in self.chunks if c.last_log_ns is not None]
        if firsts and lasts and len(firsts) == len(self.chunks):
            return min(firsts), max(lasts)
        prev = [t.prev_log_ns for t in self.topics if t.prev_log_ns is not None]
        nxt = [t.next_log_ns for t in self.topics if t.next_log_ns is not None]
        return (max(prev) if prev else None), (min(nxt) if nxt else None)

    @property
    def cycles(self) -> Optional[tuple[Optional[int], Optional[int]]]:
        """The lost cycles over the topics that have a cycle field (first, last; None = open).
        Topics whose intact neighbours are tight around the gap (a message per cycle) decide;
        a sparse topic (a status every few hundred cycles) only bounds its own loss loosely."""
        def tight(t: TopicLoss) -> bool:
            a, b = t.cycles or (None, None)
            return t.messages is not None and a is not None and b is not None and b - a + 1 <= 2 * t.messages + 2
        candidates = [t for t in self.topics if t.cycles is not None and (t.messages is None or t.messages > 0)]
        spans = [t.cycles for t in candidates if tight(t)] or [t.cycles for t in candidates]
        if not spans:
            return None
        firsts = [a for a, _ in spans]
        lasts = [b for _, b in spans]
        return (None if None in firsts else min(firsts)), (None if None in lasts else max(lasts))

    def summary(self) -> str:
        """One line: what was lost, as log times and cycles."""
        if self.no_message_lost and not self.orphans:
            extra = "".join(f"; lost {r}" for r in self.lost_records)
            return ("no message lost (the data section was read in full)" if self.in_summary
                    else "no message lost") + extra
        what = ("lost chunk" if len(self.chunks) == 1 else f"lost {len(self.chunks)} chunks" if self.chunks
                else "lost data")
        where = f" at byte {self.chunks[0].offset}" if self.chunks else f" at byte {self.offset}"
        parts = []
        a, b = self.log_range_ns
        exact = bool(self.chunks) and all(c.first_log_ns is not None for c in self.chunks)
        if exact:
            parts.append(f"log time {_range(a, b, _s)} s")
        elif a is not None or b is not None:
            parts.append(_between("log time", a, b))
        n = self.messages_lost
        if n is not None:
            parts.append(_n(n))
        c = self.cycles
        if c is not None:
            parts.append(f"cycles {_range(c[0], c[1])}")
        for cid, count, first, last in self.orphans:
            parts.append(f"{_n(count, 'intact message')} dropped: their channel {cid} has no Channel record "
                         f"left (log time {_range(first, last, _s)} s)")
        parts += [f"lost {r}" for r in self.lost_records]
        if self.no_message_lost and not self.chunks:
            what, where = "no chunk lost", ""
        return f"{what}{where}: " + (", ".join(parts) if parts else "extent unknown")

    def details(self) -> list[str]:
        """The summary line, then one line per topic."""
        return [str(self), *(f"  {t}" for t in self.topics)]

    def __str__(self) -> str:
        head = f"{self.file}: at byte {self.offset} of {self.file_size}: {self.reason}"
        if self.in_summary and self.resumed_at is None:
            return f"{head}; {self.summary()}"
        go_on = ("nothing after it is readable" if self.resumed_at is None
                 else f"read again from byte {self.resumed_at} ({self.lost_bytes} bytes skipped)")
        return f"{head}; {go_on}; {self.summary()}"


class _Damaged(Exception):
    """A record that does not read: where, why, and where it would end by its own length."""

    def __init__(self, offset: int, reason: str, end: Optional[int] = None,
                 chunk: Optional[LostChunk] = None) -> None:
        super().__init__(reason)
        self.offset, self.reason, self.end, self.chunk = offset, reason, end, chunk


class _Bad(Exception):
    """A malformed field inside one record."""


# ==== strict record parsing ============================================================
class _Cursor:
    """Little-endian fields of one record's payload; _Bad on any overrun."""

    __slots__ = ("buf", "pos", "end")

    def __init__(self, buf: bytes, pos: int = 0, end: Optional[int] = None) -> None:
        self.buf, self.pos, self.end = buf, pos, len(buf) if end is None else end

    def take(self, n: int) -> bytes:
        if n < 0 or self.pos + n > self.end:
            raise _Bad(f"a field of {n} bytes at payload byte {self.pos} runs past the record's end "
                       f"({self.end} bytes)")
        out = self.buf[self.pos:self.pos + n]
        self.pos += n
        return out

    def _num(self, fmt: str, n: int) -> int:
        return struct.unpack(fmt, self.take(n))[0]

    def u8(self) -> int:
        return self._num("<B", 1)

    def u16(self) -> int:
        return self._num("<H", 2)

    def u32(self) -> int:
        return self._num("<I", 4)

    def u64(self) -> int:
        return self._num("<Q", 8)

    def string(self) -> str:
        raw = self.take(self.u32())
        try:
            return raw.decode("utf-8")
        except UnicodeDecodeError:
            raise _Bad("a string is not UTF-8") from None

    def str_map(self) -> dict[str, str]:
        n = self.u32()
        stop = self.pos + n
        if stop > self.end:
            raise _Bad(f"a map of {n} bytes runs past the record's end")
        out: dict[str, str] = {}
        while self.pos < stop:
            k = self.string()
            out[k] = self.string()
        if self.pos != stop:
            raise _Bad("a map's entries overrun its length")
        return out

    def done(self) -> bool:
        return self.pos == self.end


@dataclass
class _ChunkHead:
    start_ns: int
    end_ns: int
    uncompressed_size: int
    crc: int
    compression: str
    records_at: int     # payload offset of the compressed records
    records_len: int


def _chunk_head(c: _Cursor) -> _ChunkHead:
    start, end, size, crc = c.u64(), c.u64(), c.u64(), c.u32()
    comp = c.string()
    n = c.u64()
    at = c.pos
    c.take(n)
    return _ChunkHead(start, end, size, crc, comp, at, n)


def _parse(opcode: int, payload: bytes) -> Any:
    """The record of ``opcode`` from its payload (mcap's record classes where they exist)."""
    c = _Cursor(payload)
    if opcode == Opcode.HEADER:
        return Header(c.string(), c.string())
    if opcode == Opcode.SCHEMA:
        sid, name, enc = c.u16(), c.string(), c.string()
        return Schema(id=sid, name=name, encoding=enc, data=c.take(c.u32()))
    if opcode == Opcode.CHANNEL:
        cid, sid, topic, enc = c.u16(), c.u16(), c.string(), c.string()
        return Channel(id=cid, schema_id=sid, topic=topic, message_encoding=enc, metadata=c.str_map())
    if opcode == Opcode.MESSAGE:
        cid, seq, log_t, pub_t = c.u16(), c.u32(), c.u64(), c.u64()
        return Message(channel_id=cid, sequence=seq, log_time=log_t, publish_time=pub_t, data=payload[c.pos:])
    if opcode == Opcode.CHUNK:
        return _chunk_head(c)
    if opcode == Opcode.MESSAGE_INDEX:
        cid, n = c.u16(), c.u32()
        if n % 16:
            raise _Bad(f"message index entries of {n} bytes: not a multiple of 16")
        raw = c.take(n)
        return ("index", cid, [struct.unpack_from("<QQ", raw, i) for i in range(0, n, 16)])
    if opcode == Opcode.ATTACHMENT:
        log_t, create_t, name, media = c.u64(), c.u64(), c.string(), c.string()
        data = c.take(c.u64())
        body_end = c.pos
        crc = c.u32()
        if crc and zlib.crc32(payload[:body_end]) != crc:
            raise _Bad("attachment does not match its CRC")
        return Attachment(log_time=log_t, create_time=create_t, name=name, media_type=media, data=data)
    if opcode == Opcode.METADATA:
        return ("metadata", c.string(), c.str_map())
    if opcode == Opcode.DATA_END:
        return ("data_end", c.u32())
    if opcode == Opcode.CHUNK_INDEX:
        start, end, off, length = c.u64(), c.u64(), c.u64(), c.u64()
        n = c.u32()
        if n % 10:
            raise _Bad(f"chunk index offsets of {n} bytes: not a multiple of 10")
        raw = c.take(n)
        offsets = dict(struct.unpack_from("<HQ", raw, i) for i in range(0, n, 10))
        mi_len, comp, csize, usize = c.u64(), c.string(), c.u64(), c.u64()
        return ("chunk_index", start, end, off, length, offsets, mi_len, comp, csize, usize)
    if opcode == Opcode.ATTACHMENT_INDEX:
        off, length = c.u64(), c.u64()
        c.u64(), c.u64(), c.u64()
        return ("attachment_index", off, length, c.string(), c.string())
    if opcode == Opcode.METADATA_INDEX:
        return ("metadata_index", c.u64(), c.u64(), c.string())
    if opcode == Opcode.STATISTICS:
        count, _schemas, _chans, _atts, _metas, _chunks = c.u64(), c.u16(), c.u32(), c.u32(), c.u32(), c.u32()
        start, end = c.u64(), c.u64()
        n = c.u32()
        if n % 10:
            raise _Bad(f"statistics counts of {n} bytes: not a multiple of 10")
        raw = c.take(n)
        return ("statistics", count, start, end, dict(struct.unpack_from("<HQ", raw, i) for i in range(0, n, 10)))
    if opcode == Opcode.SUMMARY_OFFSET:
        return ("summary_offset", c.u8(), c.u64(), c.u64())
    if opcode == Opcode.FOOTER:
        return ("footer", c.u64(), c.u64(), c.u32())
    return None


def _opname(opcode: int) -> str:
    try:
        return Opcode(opcode).name
    except ValueError:
        return f"opcode 0x{opcode:02x}"


def _decompress(head: _ChunkHead, raw: bytes) -> bytes:
    if head.compression == "":
        data = raw
    elif head.compression == "zstd":
        import zstandard
        try:
            data = zstandard.decompress(raw, max_output_size=head.uncompressed_size)
        except zstandard.ZstdError as exc:
            raise _Bad(f"zstd data does not decompress ({exc})") from None
    elif head.compression == "lz4":
        import lz4.frame
        try:
            data = lz4.frame.decompress(raw)
        except RuntimeError as exc:
            raise _Bad(f"lz4 data does not decompress ({exc})") from None
    else:
        raise _Bad(f"unknown chunk compression {head.compression!r}")
    if len(data) != head.uncompressed_size:
        raise _Bad(f"decompressed to {len(data)} bytes, the chunk says {head.uncompressed_size}")
    if head.crc and zlib.crc32(data) != head.crc:
        raise _Bad(f"records do not match the chunk's CRC (0x{zlib.crc32(data):08x}, expected 0x{head.crc:08x})")
    return data


_REC_HEAD = struct.Struct("<BQ")
_MSG_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time


def _chunk_records(head: _ChunkHead, payload: bytes, *, full: bool = True) -> list[Any]:
    """The Schema, Channel and Message records of a chunk; _Bad if anything does not read.
    With ``full=False`` messages come as (channel id, log time) only (indexing needs no more)."""
    data = _decompress(head, payload[head.records_at:head.records_at + head.records_len])
    out: list[Any] = []
    pos, end = 0, len(data)
    unpack_head, unpack_msg = _REC_HEAD.unpack_from, _MSG_HEAD.unpack_from
    while pos < end:
        if pos + _HEAD > end:
            raise _Bad(f"a record header at chunk byte {pos} is cut off by the chunk's end")
        opcode, length = unpack_head(data, pos)
        body, stop = pos + _HEAD, pos + _HEAD + length
        if stop > end:
            raise _Bad(f"a {_opname(opcode)} record at chunk byte {pos} runs past the chunk's end")
        if opcode == Opcode.MESSAGE:
            if length < 22:
                raise _Bad(f"a message record at chunk byte {pos} is too short ({length} bytes)")
            cid, seq, log_t, pub_t = unpack_msg(data, body)
            out.append(Message(cid, log_t, data[body + 22:stop], pub_t, seq) if full else (cid, log_t))
        elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            out.append(_parse(opcode, data[body:stop]))
        elif opcode < _PRIVATE:
            raise _Bad(f"a {_opname(opcode)} record at chunk byte {pos} cannot be inside a chunk")
        pos = stop
    return out


# ==== one file's index =================================================================
@dataclass
class _Unit:
    """An intact chunk or a loose message: offset, and per channel (count, first, last log time)."""

    offset: int
    is_chunk: bool
    channels: dict[int, list[int]]


@dataclass
class _Span:
    start: int
    reason: str
    resumed_at: Optional[int] = None
    chunks: list[LostChunk] = field(default_factory=list)
    index: dict[int, dict[int, list[int]]] = field(default_factory=dict)  # chunk offset -> cid -> [n, first, last]
    in_summary: bool = False
    no_message_lost: bool = False


@dataclass
class _File:
    """One .mcap file's index: its channels, schemas, intact chunks and messages, damage."""

    path: Path
    size: int
    header: Optional[Header] = None
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    counts: dict[int, int] = field(default_factory=dict)
    units: list[_Unit] = field(default_factory=list)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    metadata_records: list[tuple[int, str, dict[str, str]]] = field(default_factory=list)
    attachment_offsets: list[int] = field(default_factory=list)
    skipped_private: list[tuple[int, int, int]] = field(default_factory=list)  # (offset, opcode, bytes)
    has_message_indexes: bool = False
    expected_counts: Optional[dict[int, int]] = None   # the summary's statistics, if it is intact
    orphan_channels: set[int] = field(default_factory=set)
    damages: list[Damage] = field(default_factory=list)

    @property
    def damage(self) -> Optional[Damage]:
        return self.damages[0] if self.damages else None

    @property
    def chunk_offsets(self) -> list[int]:
        return [u.offset for u in self.units if u.is_chunk]


class _Indexer:
    """Walk one file's records, resynchronising after damage when recovering."""

    def __init__(self, idx: _File, mm: Any, recover: bool) -> None:
        self.idx, self.mm, self.recover = idx, mm, recover
        self.size = idx.size
        self.spans: list[_Span] = []
        self.summary_ok = False
        self.summary_crc_bad: Optional[str] = None
        self.chunk_index: dict[int, tuple] = {}        # chunk offset -> chunk index record
        self.known_offsets: list[int] = []             # from the summary: chunks, metadata, attachments
        self.indexed_records: dict[int, str] = {}      # from the summary: metadata/attachment offset -> what
        self.chunk_cache: dict[int, tuple[_ChunkHead, list[Any], int]] = {}
        self.mi_owner: Optional[tuple[_Span, int]] = None   # (span, lost chunk offset) of following indexes
        self.mi_next = -1
        self.seen_chunk = False

    # ---- low level -----------------------------------------------------------------
    def head(self, pos: int, limit: int) -> tuple[int, int]:
        if pos + _HEAD > limit:
            cut = "file truncated" if limit == self.size else "it runs into the summary section"
            raise _Damaged(pos, f"record header cut off ({limit - pos} of {_HEAD} bytes): {cut}")
        opcode, length = struct.unpack_from("<BQ", self.mm, pos)
        if pos + _HEAD + length > limit:
            cut = "file truncated" if limit == self.size else "it runs into the summary section"
            raise _Damaged(pos, f"{_opname(opcode)} record of {length} bytes runs past "
                                f"{'the end of the file' if limit == self.size else f'byte {limit}'}: {cut}")
        return opcode, length

    def record(self, pos: int, limit: int, allowed: set[int]) -> tuple[int, int, Any]:
        """(opcode, end, parsed record) at ``pos``; _Damaged if it does not read."""
        opcode, length = self.head(pos, limit)
        end = pos + _HEAD + length
        if opcode not in allowed and opcode < _PRIVATE:
            raise _Damaged(pos, f"{_opname(opcode)} is not a record that can be here: file corrupt", end)
        if opcode >= _PRIVATE:
            return opcode, end, None
        if opcode == Opcode.CHUNK and pos in self.chunk_cache:
            head, inner, _ = self.chunk_cache[pos]
            return opcode, end, (head, inner)
        payload = self.mm[pos + _HEAD:end]
        try:
            rec = _parse(opcode, payload)
        except _Bad as exc:
            raise _Damaged(pos, f"{_opname(opcode)} record is malformed ({exc}): file corrupt", end) from None
        if opcode == Opcode.CHUNK:
            lost = LostChunk(pos, end - pos, rec.start_ns, rec.end_ns, "chunk header")
            try:
                inner = _chunk_records(rec, payload, full=False)
            except _Bad as exc:
                raise _Damaged(pos, f"chunk does not decode ({exc}): file corrupt", end, lost) from None
            return opcode, end, (rec, inner)
        return opcode, end, rec

    def plausible_head(self, pos: int, limit: int, allowed: Iterable[int]) -> bool:
        if pos == limit:
            return True
        if pos + _HEAD > limit:
            return False
        opcode, length = struct.unpack_from("<BQ", self.mm, pos)
        return (opcode in allowed or opcode >= _PRIVATE) and pos + _HEAD + length <= limit

    def valid_at(self, pos: int, limit: int) -> bool:
        """Whether reading can go on at ``pos``: a record there validates (and what follows
        it looks like a record), without walking into a damaged chunk's inner records."""
        if pos + _HEAD > limit:
            return False
        opcode, length = struct.unpack_from("<BQ", self.mm, pos)
        if pos + _HEAD + length > limit:
            return False
        loose = self.idx.units and not self.seen_chunk
        if opcode not in _RESUME_OPCODES and not (loose and opcode in _LOOSE_OPCODES):
            return False
        if opcode == Opcode.DATA_END and length != 4:
            return False
        if opcode == Opcode.CHUNK:
            if length < 8 + 8 + 8 + 4 + 4 + 8:
                return False
            c = _Cursor(self.mm, pos + _HEAD + 28, pos + _HEAD + length)
            try:  # cheap checks first: the compression name and the records' length
                n = c.u32()
                if n > 4 or bytes(c.take(n)) not in (b"", b"zstd", b"lz4"):
                    return False
                if c.u64() != pos + _HEAD + length - c.pos:
                    return False
            except _Bad:
                return False
        try:
            opcode, end, rec = self.record(pos, limit, set(_RESUME_OPCODES) | set(_LOOSE_OPCODES))
        except _Damaged:
            return False
        if opcode == Opcode.CHUNK:
            self.chunk_cache[pos] = (rec[0], rec[1], end)
            return True
        if opcode == Opcode.MESSAGE and rec.channel_id not in self.idx.channels:
            return False
        return self.plausible_head(end, limit, _DATA_RECORDS | _SUMMARY_RECORDS)

    _SCAN = re.compile(b"[" + b"".join(re.escape(bytes([o])) for o in _RESUME_OPCODES + _LOOSE_OPCODES) + b"]")

    def resume(self, pos: int, end: Optional[int], limit: int) -> Optional[int]:
        """Where reading goes on after damage at ``pos``: the damaged record's own end if a
        record validates there, else the next offset the summary lists, else a scan."""
        if end is not None and pos < end < limit and self.valid_at(end, limit):
            return end
        for o in self.known_offsets:
            if pos < o < limit and self.valid_at(o, limit):
                return o
        m = self._SCAN.search(self.mm, pos + 1, limit)
        while m is not None:
            if self.valid_at(m.start(), limit):
                return m.start()
            m = self._SCAN.search(self.mm, m.start() + 1, limit)
        return None

    # ---- the footer and the summary ------------------------------------------------
    def read_summary(self) -> Optional[int]:
        """Parse and check the summary section; the data section's end if it is intact."""
        foot = self.size - MAGIC_SIZE - _HEAD - _FOOTER_PAYLOAD
        if foot < MAGIC_SIZE or self.mm[self.size - MAGIC_SIZE:] != MAGIC:
            return None
        opcode, length = struct.unpack_from("<BQ", self.mm, foot)
        if opcode != Opcode.FOOTER or length != _FOOTER_PAYLOAD:
            return None
        _, start, offsets_start, crc = _parse(Opcode.FOOTER, self.mm[foot + _HEAD:foot + _HEAD + _FOOTER_PAYLOAD])
        if start == 0:
            self.summary_ok = True
            return foot
        if not MAGIC_SIZE < start <= foot or not (offsets_start == 0 or start <= offsets_start <= foot):
            return None
        if crc:
            actual = zlib.crc32(self.mm[start:foot + _HEAD + 16])
            if actual != crc:
                self.summary_crc_bad = (f"summary section at byte {start} does not match the footer's CRC "
                                        f"(0x{actual:08x}, expected 0x{crc:08x})")
                return None
        pos, found = start, []
        try:
            while pos < foot:
                opcode, end, rec = self.record(pos, foot, _SUMMARY_RECORDS - {Opcode.FOOTER})
                found.append((opcode, rec))
                pos = end
        except _Damaged:
            return None
        for opcode, rec in found:
            if opcode == Opcode.SCHEMA:
                self.idx.schemas.setdefault(rec.id, rec)
            elif opcode == Opcode.CHANNEL:
                self.idx.channels.setdefault(rec.id, rec)
            elif opcode == Opcode.CHUNK_INDEX:
                self.chunk_index[rec[3]] = rec
            elif opcode == Opcode.STATISTICS:
                self.idx.expected_counts = dict(rec[4])
            elif opcode == Opcode.METADATA_INDEX:
                self.known_offsets.append(rec[1])
                self.indexed_records[rec[1]] = f"metadata record {rec[3]!r} at byte {rec[1]}"
            elif opcode == Opcode.ATTACHMENT_INDEX:
                self.known_offsets.append(rec[1])
                self.indexed_records[rec[1]] = f"attachment {rec[3]!r} at byte {rec[1]}"
        self.known_offsets = sorted(set(self.known_offsets) | set(self.chunk_index))
        self.summary_ok = True
        return start

    # ---- the walk ------------------------------------------------------------------
    def run(self) -> None:
        mm, idx = self.mm, self.idx
        pos = MAGIC_SIZE
        if mm[:MAGIC_SIZE] != MAGIC:
            if not (self.recover and self.size >= 2 * MAGIC_SIZE and mm[self.size - MAGIC_SIZE:] == MAGIC):
                raise RecordingError(f"{idx.path}: at byte 0: not an MCAP file (bad magic)")
            self.spans.append(_Span(0, "bad magic at the start of the file: file corrupt", MAGIC_SIZE,
                                    no_message_lost=True))
        limit = self.read_summary()
        self.walk(pos, limit if limit is not None else self.size, bounded=limit is not None)
        self.account_summary_chunks()  # while the file is mapped: it reads message indexes
        if self.summary_crc_bad and not any(s.in_summary for s in self.spans):
            start = struct.unpack_from("<Q", self.mm, self.size - MAGIC_SIZE - _FOOTER_PAYLOAD)[0]
            self.spans.append(_Span(start, self.summary_crc_bad, in_summary=True, no_message_lost=True))

    def walk(self, pos: int, limit: int, *, bounded: bool) -> None:
        idx = self.idx
        in_summary = False
        while pos < limit:
            allowed = _SUMMARY_RECORDS if in_summary else (_DATA_RECORDS | _SUMMARY_ONLY)
            try:
                opcode, end, rec = self.record(pos, limit, allowed)
            except _Damaged as exc:
                if in_summary:  # the messages are all read: only the summary is lost
                    self.spans.append(_Span(exc.offset, exc.reason, in_summary=True, no_message_lost=True))
                    return
                span = _Span(exc.offset, exc.reason)
                if exc.chunk is not None:
                    known = self.chunk_index.get(exc.offset)
                    span.chunks.append(self.lost_from_index(known) if known else exc.chunk)
                self.spans.append(span)
                if not self.recover:
                    return
                span.resumed_at = self.resume(exc.offset, exc.end, limit)
                if span.resumed_at is None:
                    return
                if exc.chunk is not None and span.resumed_at == exc.end:
                    self.mi_owner, self.mi_next = (span, exc.offset), exc.end
                elif self.mm[span.resumed_at] == Opcode.MESSAGE_INDEX and span.start not in self.chunk_index:
                    # Reading goes on at message indexes: those of the lost record, a chunk at
                    # the span's start (unless they match the intact chunk before it).
                    self.mi_owner, self.mi_next = (span, span.start), span.resumed_at
                pos = span.resumed_at
                continue
            if opcode == Opcode.MESSAGE_INDEX:
                idx.has_message_indexes = True
                if self.mi_owner is not None and pos == self.mi_next:
                    span, chunk_off = self.mi_owner
                    _, cid, entries = rec
                    times = [t for t, _ in entries]
                    stats = [len(entries), min(times), max(times)] if entries else None
                    prev = idx.units[-1] if idx.units and idx.units[-1].offset < span.start else None
                    if not span.chunks and prev is not None and prev.is_chunk and prev.channels.get(cid) == stats:
                        self.mi_owner = None  # the indexes of the intact chunk before the damage
                    else:
                        if not span.chunks:
                            span.chunks.append(LostChunk(chunk_off, None, None, None,
                                                         "the message indexes after it"))
                        if stats is not None:
                            span.index.setdefault(chunk_off, {})[cid] = stats
                        else:
                            span.index.setdefault(chunk_off, {})
                        self.mi_next = end
            else:
                self.mi_owner = None
            self.add(opcode, pos, rec)
            if opcode == Opcode.FOOTER:
                if self.mm[end:end + MAGIC_SIZE] != MAGIC:
                    self.spans.append(_Span(end, "no closing magic after the footer: file truncated",
                                            in_summary=True, no_message_lost=True))
                return
            if opcode == Opcode.DATA_END or opcode in _SUMMARY_ONLY:
                if bounded:
                    if end != limit:
                        self.spans.append(_Span(end, f"{limit - end} bytes between the data end record and the "
                                                     f"summary or footer the footer points to at byte {limit}: the "
                                                     "footer or the file is corrupt", in_summary=True,
                                                no_message_lost=True))
                    return
                in_summary = True
            pos = end
        if not bounded and in_summary:
            self.spans.append(_Span(pos, "the file ends inside the summary section, without a footer: "
                                         "file truncated", in_summary=True, no_message_lost=True))
        elif not bounded:
            self.spans.append(_Span(pos, "record header cut off (0 of 9 bytes): file truncated (it ends "
                                         "without a data end record, summary and footer)"))

    def add(self, opcode: int, pos: int, rec: Any) -> None:
        idx = self.idx
        if opcode >= _PRIVATE:
            length = struct.unpack_from("<Q", self.mm, pos + 1)[0]
            idx.skipped_private.append((pos, opcode, length))
        elif opcode == Opcode.HEADER:
            if idx.header is None:
                idx.header = rec
        elif opcode == Opcode.SCHEMA:
            idx.schemas.setdefault(rec.id, rec)
        elif opcode == Opcode.CHANNEL:
            idx.channels.setdefault(rec.id, rec)
        elif opcode == Opcode.MESSAGE:
            idx.units.append(_Unit(pos, False, {rec.channel_id: [1, rec.log_time, rec.log_time]}))
        elif opcode == Opcode.CHUNK:
            self.seen_chunk = True
            _, inner = rec
            stats: dict[int, list[int]] = {}
            for r in inner:
                if isinstance(r, tuple):
                    cid, log_t = r
                    s = stats.get(cid)
                    if s is None:
                        stats[cid] = [1, log_t, log_t]
                    else:
                        s[0] += 1
                        if log_t < s[1]:
                            s[1] = log_t
                        if log_t > s[2]:
                            s[2] = log_t
                elif isinstance(r, Schema):
                    idx.schemas.setdefault(r.id, r)
                elif isinstance(r, Channel):
                    idx.channels.setdefault(r.id, r)
            idx.units.append(_Unit(pos, True, stats))
            self.chunk_cache.pop(pos, None)
        elif opcode == Opcode.METADATA:
            _, name, data = rec
            idx.metadata[name] = data
            idx.metadata_records.append((pos, name, data))
        elif opcode == Opcode.ATTACHMENT:
            idx.attachment_offsets.append(pos)

    # ---- what the damage cost --------------------------------------------------------
    def lost_from_index(self, ci: tuple) -> LostChunk:
        _, start, end, off, length, _offsets, *_ = ci
        return LostChunk(off, length, start, end, "summary chunk index")

    def account_summary_chunks(self) -> None:
        """Every chunk the summary lists and that was not read belongs to a damaged span;
        its message indexes (outside the chunk) say what it held."""
        if not self.chunk_index:
            return
        intact = set(self.idx.chunk_offsets)
        for off, ci in sorted(self.chunk_index.items()):
            if off in intact:
                continue
            span = next((s for s in self.spans if not s.in_summary and s.start <= off
                         and (s.resumed_at is None or off < s.resumed_at)), None)
            if span is None:  # listed, but the walk found no damage there: say so
                span = _Span(off, "a chunk the summary lists at this offset was not found in the data section: "
                                  "file corrupt", resumed_at=off + ci[4])
                self.spans.append(span)
            if not any(c.offset == off for c in span.chunks):
                span.chunks.append(self.lost_from_index(ci))
            if off not in span.index:
                self.read_indexes(span, off, ci[5])
        self.spans.sort(key=lambda s: s.start)

    def read_indexes(self, span: _Span, chunk_off: int, offsets: Mapping[int, int]) -> None:
        got: dict[int, list[int]] = {}
        for cid, o in offsets.items():
            try:
                opcode, _, rec = self.record(o, self.size, {Opcode.MESSAGE_INDEX})
            except _Damaged:
                return  # an index is damaged too: the counts stay unknown
            if opcode != Opcode.MESSAGE_INDEX or rec[1] != cid:
                return
            if rec[2]:
                times = [t for t, _ in rec[2]]
                got[cid] = [len(rec[2]), min(times), max(times)]
        span.index[chunk_off] = got


def _stamp_cycle(obj: Any) -> tuple[Optional[int], Optional[int]]:
    cycle = getattr(obj, "cycle", None)
    cycle = int(cycle) if isinstance(cycle, int) and not isinstance(cycle, bool) else None
    stamp = None
    st = getattr(getattr(obj, "header", None), "stamp", None)
    if st is not None and hasattr(st, "sec") and hasattr(st, "nanosec"):
        stamp = int(st.sec) * 1_000_000_000 + int(st.nanosec)
    return cycle, stamp


def _unit_messages(f: _File, unit: _Unit, fh: Any = None) -> list[Message]:
    if fh is None:
        with open(f.path, "rb") as own:
            return _unit_messages(f, unit, own)
    fh.seek(unit.offset)
    head = fh.read(_HEAD)
    opcode, length = struct.unpack("<BQ", head) if len(head) == _HEAD else (0, -1)
    payload = fh.read(length) if length >= 0 else b""
    if len(payload) != length:
        raise RecordingError(f"{f.path}: at byte {unit.offset}: the file changed since it was opened")
    try:
        if not unit.is_chunk:
            return [_parse(opcode, payload)]
        head = _parse(opcode, payload)
        return [r for r in _chunk_records(head, payload) if isinstance(r, Message)]
    except _Bad as exc:
        raise RecordingError(f"{f.path}: at byte {unit.offset}: {exc} (the file changed since it was opened)") \
            from None


def _finish(f: _File, ix: _Indexer, recover: bool) -> None:
    """Turn the damaged spans into Damage records: lost chunks, per-topic losses, orphans."""
    f.counts = {}
    for u in f.units:
        for cid, (n, _, _) in u.channels.items():
            f.counts[cid] = f.counts.get(cid, 0) + n
    orphans = {cid for cid in f.counts if cid not in f.channels}
    if orphans and not recover:
        cid = min(orphans)
        first = next(u.offset for u in f.units if cid in u.channels)
        raise RecordingError(f"{f.path}: at byte {first}: message on channel {cid}, which no Channel record "
                             "defines: file corrupt; open it with recovery to read the rest")
    f.orphan_channels = orphans
    decoders: dict[int, Optional[Callable[[bytes], Any]]] = {}
    cache: dict[int, list[Message]] = {}

    def neighbour(cid: int, units: Iterable[_Unit], last: bool) -> Optional[Message]:
        for u in units:
            if cid in u.channels:
                if u.offset not in cache:
                    cache[u.offset] = _unit_messages(f, u)
                msgs = [m for m in cache[u.offset] if m.channel_id == cid]
                return msgs[-1] if last else msgs[0]
        return None

    def decode(cid: int, m: Optional[Message]) -> tuple[Optional[int], Optional[int]]:
        if m is None:
            return None, None
        if cid not in decoders:
            ch = f.channels[cid]
            sc = f.schemas.get(ch.schema_id)
            decoders[cid] = (_make_decoder(sc.name, sc.encoding, sc.data.decode("utf-8", "replace"),
                                           ch.message_encoding, quiet=True) if sc else None)
        fn = decoders[cid]
        if fn is None:
            return None, None
        try:
            return _stamp_cycle(fn(m.data))
        except Exception:  # a neighbour that does not decode only costs the cycle figure
            return None, None

    # Messages whose Channel record is gone go with the last damaged span before their first one.
    orphan_of: dict[int, int] = {}
    for cid in sorted(orphans):
        first = next(u.offset for u in f.units if cid in u.channels)
        spans = [i for i, s in enumerate(ix.spans) if s.start < first]
        orphan_of[cid] = spans[-1] if spans else -1
    if any(i < 0 for i in orphan_of.values()):
        first = min(next(u.offset for u in f.units if cid in u.channels)
                    for cid, i in orphan_of.items() if i < 0)
        ix.spans.insert(0, _Span(first, "messages on a channel that no Channel record defines: file corrupt",
                                 first, no_message_lost=True))
        orphan_of = {cid: (i + 1 if i >= 0 else 0) for cid, i in orphan_of.items()}

    built: list[Damage] = []
    for i, s in enumerate(ix.spans):
        lost_orphans = tuple((cid, sum(u.channels[cid][0] for u in f.units if cid in u.channels),
                              min(u.channels[cid][1] for u in f.units if cid in u.channels),
                              max(u.channels[cid][2] for u in f.units if cid in u.channels))
                             for cid in sorted(orphans) if orphan_of[cid] == i)
        end = f.size if s.resumed_at is None else s.resumed_at
        records = tuple(what for o, what in sorted(ix.indexed_records.items()) if s.start <= o < end
                        and o not in {m[0] for m in f.metadata_records} and o not in f.attachment_offsets)
        # With an intact summary, a span holding no chunk it lists lost no message.
        quiet = s.no_message_lost or s.in_summary or (ix.summary_ok and not s.chunks)
        if quiet:
            built.append(Damage(f.path, min(s.start, f.size), f.size, s.reason, s.resumed_at,
                                in_summary=s.in_summary, orphans=lost_orphans, no_message_lost=True,
                                lost_records=records))
            continue
        before = [u for u in reversed(f.units) if u.offset < s.start]
        after = [u for u in f.units if u.offset >= end]
        indexed = bool(s.chunks) and all(c.offset in s.index for c in s.chunks)
        chunks = []
        for c in sorted(s.chunks, key=lambda c: c.offset):
            first_log, last_log = c.first_log_ns, c.last_log_ns
            if first_log is None and s.index.get(c.offset):  # only its message indexes are known
                first_log = min(v[1] for v in s.index[c.offset].values())
                last_log = max(v[2] for v in s.index[c.offset].values())
            chunks.append(LostChunk(c.offset, c.length, first_log, last_log, c.source, c.offset in s.index))
        chunks = tuple(chunks)
        topics = []
        for cid, ch in sorted(f.channels.items(), key=lambda kv: kv[1].topic):
            lost = [s.index[c.offset][cid] for c in s.chunks if c.offset in s.index and cid in s.index[c.offset]]
            n = sum(x[0] for x in lost) if indexed else None
            if indexed and not n:
                continue
            prev, nxt = neighbour(cid, before, True), neighbour(cid, after, False)
            if n is None and prev is None and nxt is None:
                continue
            (pc, ps), (nc, ns) = decode(cid, prev), decode(cid, nxt)
            topics.append(TopicLoss(
                ch.topic, n, min(x[1] for x in lost) if lost else None, max(x[2] for x in lost) if lost else None,
                prev.log_time if prev else None, nxt.log_time if nxt else None, pc, nc, ps, ns))
        built.append(Damage(f.path, s.start, f.size, s.reason, s.resumed_at, chunks, tuple(topics),
                            orphans=lost_orphans, lost_records=records))
    f.damages = _fill_counts(f, built)
    for c in orphans:
        f.counts.pop(c, None)


def _fill_counts(f: _File, damages: list[Damage]) -> list[Damage]:
    """With the summary's statistics, a topic's lost messages that only one span can hold
    (its message indexes unreadable) are counted there: total lost minus the other spans'."""
    if f.expected_counts is None:
        return damages
    topic_of = {cid: ch.topic for cid, ch in f.channels.items()}
    for cid, expected in f.expected_counts.items():
        topic = topic_of.get(cid)
        lost = expected - f.counts.get(cid, 0)
        if topic is None or lost <= 0:
            continue
        holders = [(i, j) for i, d in enumerate(damages) for j, t in enumerate(d.topics) if t.topic == topic]
        unknown = [(i, j) for i, j in holders if damages[i].topics[j].messages is None]
        if len(unknown) != 1:
            continue
        known = sum(damages[i].topics[j].messages or 0 for i, j in holders if (i, j) not in unknown)
        i, j = unknown[0]
        topics = list(damages[i].topics)
        topics[j] = replace(topics[j], messages=lost - known)
        damages[i] = replace(damages[i], topics=tuple(topics))
    return damages


def _index_file(path: Path, *, recover: bool) -> _File:
    """Walk the file's records once, indexing chunks, schemas, channels and message counts."""
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read ({exc.strerror})") from None
    idx = _File(path=path, size=size)
    if size < MAGIC_SIZE:
        raise RecordingError(f"{path}: at byte 0: not an MCAP file ({size} bytes, shorter than its magic)")
    try:
        with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as mm:
            ix = _Indexer(idx, mm, recover)
            ix.run()
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read ({exc.strerror})") from None
    if ix.spans and not recover:
        first = min(ix.spans, key=lambda s: s.start)
        more = f" (and {len(ix.spans) - 1} more damaged spans)" if len(ix.spans) > 1 else ""
        raise RecordingError(f"{path}: at byte {min(first.start, size)} of {size}: {first.reason}{more}; open it "
                             "with recovery (BagReader(..., recover=True), `--recover`) to read every intact "
                             "chunk, or rewrite it with `rabbit replay FILE --repair OUT`")
    _finish(idx, ix, recover)
    return idx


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
        self._files: list[_File] = []
        self._missing: list[Damage] = []
        for p in _bag_files(self.path):
            if recover and not p.exists():
                self._missing.append(Damage(p, 0, 0, "listed in metadata.yaml but missing: every message of "
                                                     "it is lost"))
                continue
            self._files.append(_index_file(p, recover=recover))
        if not self._files:
            raise RecordingError(f"{self.path}: none of the recording's files exists")
        self._decoders: dict[str, Optional[Callable[[bytes], Any]]] = {}
        self.skipped_topics: dict[str, str] = {}
        self.qos_problems: dict[str, str] = {}
        self._topics = self._collect_topics()

    # ---- what is in it ------------------------------------------------------------
    @property
    def files(self) -> list[Path]:
        """The .mcap files read (a rosbag2 directory's, in recording order)."""
        return [f.path for f in self._files]

    @property
    def damage(self) -> list[Damage]:
        """Every damaged span, file by file, in file order (empty for an intact recording)."""
        return self._missing + [d for f in self._files for d in f.damages]

    @property
    def lost_messages(self) -> Optional[dict[str, int]]:
        """Messages lost per topic, from the summary's statistics (None if a file has none)."""
        out: dict[str, int] = {}
        for f in self._files:
            if f.expected_counts is None:
                return None
            for cid, n in f.expected_counts.items():
                ch = f.channels.get(cid)
                lost = n - f.counts.get(cid, 0)
                if lost:
                    key = ch.topic if ch else f"channel {cid}"
                    out[key] = out.get(key, 0) + lost
        return out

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
        """Intact chunks read."""
        return sum(len(f.chunk_offsets) for f in self._files)

    @property
    def chunk_compressions(self) -> set[str]:
        """The compressions of the intact chunks ("" = none)."""
        out: set[str] = set()
        for f in self._files:
            with open(f.path, "rb") as fh:
                for o in f.chunk_offsets:
                    fh.seek(o + _HEAD + 28)
                    n = struct.unpack("<I", fh.read(4))[0]
                    out.add(fh.read(n).decode("utf-8", "replace"))
        return out

    @property
    def rosbag2_metadata(self) -> Optional[dict[str, Any]]:
        """The last ``rosbag2`` metadata record's ``serialized_metadata``, parsed (None if
        absent), as rosbag2's MCAP storage reads it (the last record wins)."""
        for f in self._files:
            recs = [(o, d) for o, name, d in f.metadata_records if name == "rosbag2"]
            if recs and recs[-1][1].get("serialized_metadata"):
                offset, data = recs[-1]
                try:
                    doc = yaml.safe_load(data["serialized_metadata"])
                except yaml.YAMLError as exc:
                    raise RecordingError(f"{f.path}: at byte {offset}: the rosbag2 metadata record is not YAML "
                                         f"({exc})") from None
                if not isinstance(doc, dict):
                    raise RecordingError(f"{f.path}: at byte {offset}: the rosbag2 metadata record is not a map")
                return doc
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
    def metadata_records(self) -> list[tuple[str, dict[str, str]]]:
        """Every metadata record of every file, in file order, duplicates included."""
        return [(name, dict(data)) for f in self._files for _, name, data in f.metadata_records]

    def attachments(self) -> Iterator[Attachment]:
        """The intact attachment records, in file order."""
        for f in self._files:
            for o in f.attachment_offsets:
                with open(f.path, "rb") as fh:
                    fh.seek(o)
                    opcode, length = struct.unpack("<BQ", fh.read(_HEAD))
                    yield _parse(opcode, fh.read(length))

    @property
    def skipped_records(self) -> list[str]:
        """Private records (opcodes 0x80-0xFF) the reader skipped, as 'file: at byte N: ...'."""
        return [f"{f.path}: at byte {o}: private record opcode 0x{op:02x} of {n} bytes skipped"
                for f in self._files for o, op, n in f.skipped_private]

    @property
    def topics(self) -> Mapping[str, TopicInfo]:
        return dict(self._topics)

    @property
    def message_count(self) -> int:
        return sum(t.message_count for t in self._topics.values())

    def _collect_topics(self) -> dict[str, TopicInfo]:
        out: dict[str, TopicInfo] = {}
        for f in self._files:
            for cid, ch in sorted(f.channels.items()):
                schema = f.schemas.get(ch.schema_id)
                prev = out.get(ch.topic)
                qos_text = ch.metadata.get("offered_qos_profiles", "")
                try:
                    qos = tuple(parse_qos_profiles(qos_text, f"{f.path} topic {ch.topic} offered_qos_profiles"))
                except RecordingError as exc:
                    warnings.warn(f"{exc}: the topic's QoS is read as none", RecordingWarning, stacklevel=3)
                    self.qos_problems[ch.topic] = str(exc)
                    qos = ()
                out[ch.topic] = TopicInfo(
                    name=ch.topic, type_name=schema.name if schema else "",
                    message_count=(prev.message_count if prev else 0) + f.counts.get(cid, 0),
                    message_encoding=ch.message_encoding, qos_profiles=qos,
                    type_hash=ch.metadata.get("topic_type_hash", ""),
                    schema_encoding=schema.encoding if schema else "",
                    schema_text=schema.data.decode("utf-8", "replace") if schema else "")
        return out

    def undecodable(self) -> dict[str, str]:
        """Topics whose messages cannot be decoded, with why (checked without decoding)."""
        return {t: why for t, info in self._topics.items() if (why := _undecodable(info)) is not None}

    # ---- messages -----------------------------------------------------------------
    def messages(self, topics: Optional[Iterable[str]] = None) -> Iterator[BagMessage]:
        """Messages in file order (log-time order for this project's recordings)."""
        wanted = set(topics) if topics is not None else None
        for f in self._files:
            yield from self._file_messages(f, wanted)

    def _file_messages(self, f: _File, wanted: Optional[set[str]]) -> Iterator[BagMessage]:
        with open(f.path, "rb") as fh:
            for unit in f.units:
                for r in _unit_messages(f, unit, fh):
                    ch = f.channels.get(r.channel_id)
                    if ch is None:  # its Channel record was lost: counted in the damage report
                        continue
                    if wanted is None or ch.topic in wanted:
                        yield BagMessage(ch.topic, r.log_time, r.publish_time, r.data, r.sequence, f.path,
                                         unit.offset)

    def decoder(self, topic: str, *, _stacklevel: int = 2) -> Optional[Callable[[bytes], Any]]:
        """A CDR decoder for ``topic`` built from its embedded schema; None (and an
        UnknownTypeWarning naming the topic and type) if there is none."""
        if topic in self._decoders:
            return self._decoders[topic]
        info = self._topics.get(topic)
        if info is None:
            raise RecordingError(f"{self.path}: no topic {topic} (recorded: {', '.join(sorted(self._topics))})")
        why = _undecodable(info)
        fn = None
        if why is None:
            fn = _make_decoder(info.type_name, info.schema_encoding, info.schema_text, info.message_encoding)
            if fn is None:
                why = f"its {ROS2MSG} schema does not parse"
            elif isinstance(fn, str):
                why, fn = fn, None
        self._decoders[topic] = fn
        if fn is None:
            self.skipped_topics[topic] = f"type {info.type_name or '(none)'}: {why}"
            warnings.warn(f"{self.path}: topic {topic} of type {info.type_name or '(none)'} is skipped: {why}",
                          UnknownTypeWarning, stacklevel=_stacklevel)
        return fn

    def decoded(self, topics: Optional[Iterable[str]] = None) -> Iterator[tuple[BagMessage, Any]]:
        """(message, decoded object) pairs; topics of undecodable types are skipped with an
        UnknownTypeWarning naming the topic and the type."""
        names = list(topics) if topics is not None else list(self._topics)
        usable = set()
        for t in names:
            if t in self._topics and self.decoder(t, _stacklevel=4) is not None:
                usable.add(t)
        for m in self.messages(usable):
            fn = self._decoders[m.topic]
            try:
                yield m, fn(m.data)  # type: ignore[misc]
            except Exception as exc:  # mcap_ros2 raises plain errors on bad CDR
                raise RecordingError(f"{m.file}: at byte {m.offset} (the record holding it): topic {m.topic}, "
                                     f"message at log time {m.log_time_ns} ns does not decode with its schema "
                                     f"{self._topics[m.topic].type_name} ({type(exc).__name__}: {exc})") from None


def _undecodable(info: TopicInfo) -> Optional[str]:
    if not info.type_name:
        return "no schema"
    if info.schema_encoding != ROS2MSG:
        return f"schema encoding {info.schema_encoding or 'none'}, not {ROS2MSG}"
    if info.message_encoding != "cdr":
        return f"message encoding {info.message_encoding or 'none'}, not cdr"
    return None


def _make_decoder(type_name: str, schema_encoding: str, schema_text: str, message_encoding: str,
                  *, quiet: bool = False) -> Any:
    """A decoder function; None if the schema is not ros2msg/cdr or does not parse (or, unless
    ``quiet``, the reason as a string)."""
    if schema_encoding != ROS2MSG or message_encoding != "cdr" or not type_name:
        return None
    try:
        from mcap_ros2._dynamic import generate_dynamic
    except ImportError:
        raise RecordingError("decoding recordings needs the mcap-ros2-support package "
                             "(pip name mcap-ros2-support) in the environment") from None
    try:
        types = generate_dynamic(type_name, schema_text)
    except Exception as exc:  # the vendored msg parser raises assorted errors on a bad text
        return None if quiet else f"its {ROS2MSG} schema does not parse ({type(exc).__name__}: {exc})"
    fn = types.get(type_name)
    if fn is None and not quiet:
        return f"its {ROS2MSG} schema does not define {type_name}"
    return fn


def content_key(m: BagMessage) -> tuple[int, int, bytes]:
    """A stable order for messages of one topic that depends on nothing but their content:
    (log time, publish time, a digest of the bytes). Equal-log-time messages sort the same
    whatever order the file holds them in."""
    return m.log_time_ns, m.publish_time_ns, hashlib.blake2b(m.data, digest_size=16).digest()


__all__ = ["BagReader", "BagMessage", "TopicInfo", "Damage", "LostChunk", "TopicLoss", "RecordingWarning",
           "UnknownTypeWarning",
           "MAGIC", "content_key"]
