"""Raw-CDR codec for the graph's control-path messages: CDR bytes <-> plain fields, no message objects.

What a ``raw=True`` subscription delivers, what ``rclpy.serialization.serialize_message``
returns and what ``publisher.publish(bytes)`` sends are the same thing: a 4-byte
encapsulation header followed by the message in plain CDR (XCDR1), as Fast DDS writes
it. This module reads and writes those bytes directly, from a layout compiled once per
type, so a node shell can skip rclpy's conversion to and from Python message objects
(the cost measured by ``python -m rabbit_runtime.codec_bench``). It imports neither rclpy
nor the message packages: the field lists are below (``SPECS``, the same as the generated
classes' ``get_fields_and_field_types()``, checked by the tests), and ``spec_of_class()``
derives one from any generated class for other types.

    from rabbit_runtime.codec import codec_for, joint_state_codec
    sensors = codec_for("rabbit_msgs/msg/RawSensors")
    m = sensors.decode(raw_bytes)                # a namedtuple: m.cycle, m.joint_counts (4 ints), ...
    out = codec_for("rabbit_msgs/msg/MotorCommand").encode(
        header_stamp_sec=s, header_stamp_nanosec=ns, cycle=k, effort=u, mode=2)   # -> bytes
    pub.publish(out)

Wire format (the rules the encoder follows and the decoder checks)
-----------------------------------------------------------------
* bytes 0-1 of the buffer: encapsulation ``00 01`` = CDR little-endian (the only one
  accepted; big-endian, parameter-list and XCDR2 encapsulations are refused); bytes 2-3:
  options, written 0, ignored when read.
* the payload starts at byte 4; every primitive is aligned to its own size (1, 2, 4, 8 --
  doubles and uint64 on 8) **relative to the payload start**, padding written as zero
  (Fast DDS's ``serialize_message`` leaves whatever was in memory there; the decoder never
  reads padding).
* bool: one byte, 0 or 1 (anything else is refused; Fast CDR would take it as true).
* fixed arrays ``T[N]``: N elements back to back, aligned as one T.
* string: uint32 length *including* the terminating NUL, the UTF-8 bytes, NUL; an empty
  string is length 1 and a NUL. (A length of 0 is read as the empty string, as Fast CDR
  does; a missing NUL, a NUL inside or invalid UTF-8 is refused, both ways -- Fast CDR would
  let them through, and rclpy would cut the string at the first NUL.)
* sequence ``sequence<T>``: uint32 count (aligned 4), then the elements aligned as T; an
  empty sequence is the count alone (no alignment for elements that are not there).
* nested messages (Header, Time) are inlined field by field, no alignment of their own.
* length: a buffer must hold the whole message. Bytes after its end are accepted up to
  ``Codec.max_trailing`` = 3 + 8 per unbounded sequence field: between processes DDS pads
  every serialized payload to a multiple of 4 bytes (RTPS; measured: a 74-byte RawSensors
  arrives as 76 bytes, typed or raw, options still 0), and ``serialize_message`` sizes its
  buffer by Fast DDS's estimate, which reserves alignment an empty sequence does not use and
  leaves it at the end. More is a wrong length.

Any violation raises :class:`CodecError` (a RabbitError and a ValueError) naming the type,
the byte offset in the buffer (and in the payload) and what was expected.

Plain fields
------------
Nested fields are flattened with ``_``: ``header.stamp.sec`` is ``header_stamp_sec``.
``decode`` returns a namedtuple named after the type with one entry per leaf field, in
declaration order: ints for integer types, bool for bool, float for double, tuples for
fixed arrays and sequences, str for strings, a tuple of str for string sequences.
``encode`` takes the same fields (positional in that order, or by keyword; a missing one
is the message's default) and returns ``bytes`` -- the one type ``Publisher.publish``
accepts for raw data, so one ``struct.pack`` straight into a new bytes object is the
cheapest write (packing into a reused bytearray would cost a copy to bytes anyway).
Arrays and sequences may be tuples, lists or numpy arrays. ``encode(*codec.decode(b))``
gives back the message of ``b`` (padding zeroed, no trailing bytes).

Speed: per type, an encoder and a decoder are generated once (Python source compiled like
``collections.namedtuple`` does); per *shape* (the byte length of each string and the count
of each sequence) one ``struct.Struct`` covers the whole message. A decoder looks the shape
up by the buffer's length, unpacks in one call and checks the length fields, bools and NULs
against that shape; any mismatch goes through the reference walker (``Codec.walk``), which
validates everything and reports the first problem with its offset. A string sequence is one
block whose parse is memoised (the JointState names: the same 7 names every cycle), and an
encoder keeps the encoded block of its default (``joint_state_codec()``: the graph's 7 names,
template bytes spliced in whole).

The graph's types on the wire (units from the .msg files)
----------------------------------------------------------
Bytes = the whole buffer, header included, with ``frame_id`` '' and the defaults of the
variable parts named; @ = payload offset (add 4 for the buffer offset). Every type but
Clock starts with std_msgs/Header: stamp.sec int32 @0 [s], stamp.nanosec uint32 @4 [ns],
frame_id string @8 (length 1, NUL), padding to 16, so ``cycle`` (uint64) is @16.

============ ===== ==================================================================
type         bytes layout after the header
============ ===== ==================================================================
RawSensors     74  cycle u64 @16; joint_counts i32[4] @24 [counts, 8192/rev];
                   motor_counts i32[4] @40 [counts, 12500/joint rev]; torso_counts @56,
                   boom_surge_counts @60, boom_pitch_counts @64 i32 [counts];
                   contact bool[2] @68
MotorCommand   61  cycle u64 @16; effort f64[4] @24 [N m]; mode u8 @56
ContactState   40  cycle u64 @16; raw bool[2] @24; contact bool[2] @26; bounces u32[2] @28
HybridState   277  cycle u64 @16; stance_leg u8 @24; q f64[7] @32 [m, m, rad x5];
                   v f64[7] @88 [m/s, m/s, rad/s x5]; theta @144 [rad], theta_dot @152
                   [rad/s], sigma @160 [kg m^2/s] f64; com, com_velocity, hip,
                   hip_velocity, swing_foot, swing_foot_velocity f64[2] @168..@248
                   [m, m/s]; boom_height_error f64 @264 [m]; valid bool @272
GaitPhase      57  cycle u64 @16; phase u8 @24; previous_phase u8 @25; transition bool
                   @26; step u32 @28; time_in_phase f64 @32 [s]; theta_at_transition
                   f64 @40 [rad]; reason string @48 (57 bytes + its UTF-8 length)
HzdStatus     190  cycle u64 @16; gait string @24; then, aligned to 8 after it (@32 with
                   gait '', @40 with 'walk_0p75'): theta [rad], s [1], y, dy, h_desired,
                   h_actual f64[4] [rad, rad/s], torso_offset f64 [rad], saturated
                   bool, mode u8
PlantState    120  cycle u64 @16; in_contact bool[2] @24; normal_force f64[2] @32 [N];
                   tangential_force f64[2] @48 [N]; kinetic_energy @64, potential_energy
                   @72 f64 [J]; applied_effort f64[4] @80 [N m]; events string[] @112
                   (120 bytes with no events)
JointState    256  as the graph sends it: name string[7] @16 (the 7 joint names, a
                   107-byte block); position f64 seq @124 (count, pad, 7 values @128)
                   [m, m, rad x5]; velocity f64 seq @184 (values @192) [m/s, rad/s];
                   effort f64 seq @248, empty (316 bytes with 7 efforts [N m])
Clock          12  clock.sec i32 @0 [s], clock.nanosec u32 @4 [ns] (sim time)
============ ===== ==================================================================

(The exact sizes are ``Codec.size()``; a test checks this table against them.)
"""
from __future__ import annotations

import keyword
import re
import struct
from collections import namedtuple
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

from rabbit_description.errors import RabbitError

__all__ = ["CodecError", "Codec", "SPECS", "CONTROL_PATH_TYPES", "codec_for", "joint_state_codec",
           "spec_of_class", "register_spec"]


class CodecError(RabbitError, ValueError):
    """A CDR buffer that is not a valid message of the type (truncated, wrong length, bad
    field), or a value that cannot be encoded; the message names the type, the field or the
    byte offset, and what was expected."""


# ---- the field lists (same syntax as get_fields_and_field_types(); tests compare) -----------------
SPECS: Dict[str, Tuple[Tuple[str, str], ...]] = {
    "builtin_interfaces/msg/Time": (("sec", "int32"), ("nanosec", "uint32")),
    "std_msgs/msg/Header": (("stamp", "builtin_interfaces/Time"), ("frame_id", "string")),
    "rosgraph_msgs/msg/Clock": (("clock", "builtin_interfaces/Time"),),
    "sensor_msgs/msg/JointState": (("header", "std_msgs/Header"), ("name", "sequence<string>"),
                                   ("position", "sequence<double>"), ("velocity", "sequence<double>"),
                                   ("effort", "sequence<double>")),
    "rabbit_msgs/msg/RawSensors": (("header", "std_msgs/Header"), ("cycle", "uint64"),
                                   ("joint_counts", "int32[4]"), ("motor_counts", "int32[4]"),
                                   ("torso_counts", "int32"), ("boom_surge_counts", "int32"),
                                   ("boom_pitch_counts", "int32"), ("contact", "boolean[2]")),
    "rabbit_msgs/msg/MotorCommand": (("header", "std_msgs/Header"), ("cycle", "uint64"), ("effort", "double[4]"),
                                     ("mode", "uint8")),
    "rabbit_msgs/msg/ContactState": (("header", "std_msgs/Header"), ("cycle", "uint64"), ("raw", "boolean[2]"),
                                     ("contact", "boolean[2]"), ("bounces", "uint32[2]")),
    "rabbit_msgs/msg/HybridState": (("header", "std_msgs/Header"), ("cycle", "uint64"), ("stance_leg", "uint8"),
                                    ("q", "double[7]"), ("v", "double[7]"), ("theta", "double"),
                                    ("theta_dot", "double"), ("sigma", "double"), ("com", "double[2]"),
                                    ("com_velocity", "double[2]"), ("hip", "double[2]"),
                                    ("hip_velocity", "double[2]"), ("swing_foot", "double[2]"),
                                    ("swing_foot_velocity", "double[2]"), ("boom_height_error", "double"),
                                    ("valid", "boolean")),
    "rabbit_msgs/msg/GaitPhase": (("header", "std_msgs/Header"), ("cycle", "uint64"), ("phase", "uint8"),
                                  ("previous_phase", "uint8"), ("transition", "boolean"), ("step", "uint32"),
                                  ("time_in_phase", "double"), ("theta_at_transition", "double"),
                                  ("reason", "string")),
    "rabbit_msgs/msg/HzdStatus": (("header", "std_msgs/Header"), ("cycle", "uint64"), ("gait", "string"),
                                  ("theta", "double"), ("s", "double"), ("y", "double[4]"), ("dy", "double[4]"),
                                  ("h_desired", "double[4]"), ("h_actual", "double[4]"),
                                  ("torso_offset", "double"), ("saturated", "boolean"), ("mode", "uint8")),
    "rabbit_msgs/msg/PlantState": (("header", "std_msgs/Header"), ("cycle", "uint64"), ("in_contact", "boolean[2]"),
                                   ("normal_force", "double[2]"), ("tangential_force", "double[2]"),
                                   ("kinetic_energy", "double"), ("potential_energy", "double"),
                                   ("applied_effort", "double[4]"), ("events", "sequence<string>")),
}

# The per-cycle topics' types (the ones this codec is for).
CONTROL_PATH_TYPES = ("rabbit_msgs/msg/RawSensors", "rabbit_msgs/msg/MotorCommand", "rabbit_msgs/msg/ContactState",
                      "rabbit_msgs/msg/HybridState", "rabbit_msgs/msg/GaitPhase", "rabbit_msgs/msg/HzdStatus",
                      "sensor_msgs/msg/JointState", "rosgraph_msgs/msg/Clock", "rabbit_msgs/msg/PlantState")

# primitive type -> (struct code, size = alignment)
_PRIMS = {"boolean": ("?", 1), "octet": ("B", 1), "byte": ("B", 1), "uint8": ("B", 1), "int8": ("b", 1),
          "char": ("B", 1), "uint16": ("H", 2), "int16": ("h", 2), "uint32": ("I", 4), "int32": ("i", 4),
          "uint64": ("Q", 8), "int64": ("q", 8), "float": ("f", 4), "double": ("d", 8)}
_INT_RANGE = {"B": (0, 2**8 - 1), "b": (-2**7, 2**7 - 1), "H": (0, 2**16 - 1), "h": (-2**15, 2**15 - 1),
              "I": (0, 2**32 - 1), "i": (-2**31, 2**31 - 1), "Q": (0, 2**64 - 1), "q": (-2**63, 2**63 - 1)}
_RE_ARRAY = re.compile(r"^(.+)\[(\d+)\]$")
_RE_SEQ = re.compile(r"^sequence<(.+?)(?:,\s*\d+)?>$")
_RE_BSTR = re.compile(r"^string<\d+>$")
_MAX_SHAPES = 64        # compiled shapes kept per codec (beyond: cleared, recompiled on demand)
_MAX_MEMO = 64          # memoised string-sequence blocks per field
_U32 = struct.Struct("<I")


def register_spec(type_name: str, fields: Sequence[Tuple[str, str]]) -> None:
    """Add a type's field list (``pkg/msg/Name``, [(field, type string), ...]) for ``codec_for``."""
    SPECS[_full_name(type_name)] = tuple((str(n), str(t)) for n, t in fields)


def spec_of_class(msg_class) -> Dict[str, Tuple[Tuple[str, str], ...]]:
    """The field lists of a generated message class and of every type nested in it, from its
    ``get_fields_and_field_types()`` (imports the nested types' packages; not for the hot path)."""
    import importlib
    out: Dict[str, Tuple[Tuple[str, str], ...]] = {}

    def visit(cls) -> str:
        mod = cls.__module__.split(".")  # pkg.msg._name
        name = f"{mod[0]}/{mod[1]}/{cls.__name__}"
        if name in out:
            return name
        fields = tuple(cls.get_fields_and_field_types().items())
        out[name] = fields
        for _, t in fields:
            base = _element_type(t)
            if "/" in base:
                pkg, typ = base.split("/")[0], base.split("/")[-1]
                visit(getattr(importlib.import_module(f"{pkg}.msg"), typ))
        return name

    visit(msg_class)
    return out


def _full_name(t: str) -> str:
    """'std_msgs/Header' -> 'std_msgs/msg/Header' (the field-type spelling -> the type name)."""
    parts = t.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else t


def _element_type(t: str) -> str:
    m = _RE_ARRAY.match(t) or _RE_SEQ.match(t)
    return m.group(1) if m else t


# ---- layout ---------------------------------------------------------------------------------------
class _Leaf:
    """One flattened field. kind: prim | array | string | seq (of a primitive) | strseq."""
    __slots__ = ("name", "path", "kind", "code", "size", "count", "default")

    def __init__(self, name, path, kind, code="", size=1, count=0, default=None):
        self.name, self.path, self.kind, self.code, self.size, self.count = name, path, kind, code, size, count
        self.default = default

    @property
    def variable(self) -> bool:
        return self.kind in ("string", "seq", "strseq")


def _leaves(type_name: str, specs: Mapping[str, Sequence[Tuple[str, str]]], prefix: Tuple[str, ...] = ()
            ) -> List[_Leaf]:
    if type_name not in specs:
        raise CodecError(f"no field list for type '{type_name}' (register_spec() or spec_of_class())")
    out: List[_Leaf] = []
    for fname, t in specs[type_name]:
        path = prefix + (fname,)
        name = "_".join(path)
        m_arr, m_seq = _RE_ARRAY.match(t), _RE_SEQ.match(t)
        if t in _PRIMS:
            code, size = _PRIMS[t]
            out.append(_Leaf(name, path, "prim", code, size, default=_zero(code)))
        elif t == "string" or _RE_BSTR.match(t):
            out.append(_Leaf(name, path, "string", default=""))
        elif m_arr and m_arr.group(1) in _PRIMS:
            code, size = _PRIMS[m_arr.group(1)]
            n = int(m_arr.group(2))
            out.append(_Leaf(name, path, "array", code, size, n, default=(_zero(code),) * n))
        elif m_seq and m_seq.group(1) in _PRIMS:
            code, size = _PRIMS[m_seq.group(1)]
            out.append(_Leaf(name, path, "seq", code, size, default=()))
        elif m_seq and (m_seq.group(1) == "string" or _RE_BSTR.match(m_seq.group(1))):
            out.append(_Leaf(name, path, "strseq", default=()))
        elif "/" in t and not (m_arr or m_seq or "<" in t):
            out.extend(_leaves(_full_name(t), specs, path))
        else:
            raise CodecError(f"{type_name}: field '{fname}' of type '{t}' is not supported by the raw codec "
                             "(wstring, arrays of strings or of messages)")
    return out


def _zero(code: str):
    return False if code == "?" else 0.0 if code in "fd" else 0


def _pad(pos: int, align: int) -> int:
    return (-pos) % align


# ---- the codec --------------------------------------------------------------------------------------
class Codec:
    """Encoder/decoder of one message type's CDR bytes (see the module's text).

    ``defaults``: field -> default value of ``encode`` (e.g. JointState's names); a string
    sequence's default is kept encoded and spliced in whole when the argument *is* it.
    """

    def __init__(self, type_name: str, *, defaults: Optional[Mapping[str, Any]] = None,
                 specs: Optional[Mapping[str, Sequence[Tuple[str, str]]]] = None):
        self.type_name = _full_name(type_name)
        self.short_name = self.type_name.split("/")[-1]
        self.leaves = _leaves(self.type_name, specs or SPECS)
        self.field_names = tuple(lf.name for lf in self.leaves)
        bad = [n for n in self.field_names if keyword.iskeyword(n) or not n.isidentifier()]
        if bad:
            raise CodecError(f"{self.type_name}: field names {bad} are not Python identifiers")
        if len(set(self.field_names)) != len(self.field_names):
            raise CodecError(f"{self.type_name}: flattened field names collide: {self.field_names}")
        for k, v in (defaults or {}).items():
            if k not in self.field_names:
                raise CodecError(f"{self.type_name}: default for unknown field '{k}' (fields: {self.field_names})")
            leaf = self.leaves[self.field_names.index(k)]
            leaf.default = tuple(v) if leaf.kind in ("array", "seq", "strseq") else v
        self.Record = namedtuple(self.short_name, self.field_names)
        # bytes a buffer may carry after the message's end: DDS's padding to 4, serialize_message's estimate
        self.max_trailing = 3 + 8 * sum(1 for lf in self.leaves if lf.kind in ("seq", "strseq"))
        self._dec_shapes: Dict[int, tuple] = {}     # buffer length -> (unpack, expected..., element unpackers...)
        self._enc_shapes: Dict[tuple, Any] = {}     # shape -> Struct.pack
        self._memo: List[Dict[bytes, tuple]] = [dict() for _ in self.leaves]
        self._build()

    # -- public API --------------------------------------------------------------------------
    def decode(self, data) -> tuple:
        """CDR bytes (bytes, bytearray or memoryview; with the 4-byte header) -> a Record."""
        return self._decode(data)

    def encode(self, *args, **kwargs) -> bytes:
        """Plain fields (positional in ``field_names`` order, or by keyword) -> CDR bytes."""
        return self._encode(*args, **kwargs)

    def decode_dict(self, data) -> Dict[str, Any]:
        return dict(zip(self.field_names, self._decode(data)))

    def defaults(self) -> tuple:
        """The Record of the message's default values (as a default-constructed message)."""
        return self.Record(*(lf.default for lf in self.leaves))

    def size(self, record: Optional[tuple] = None) -> int:
        """Bytes of the encoded message (of the defaults when ``record`` is None), header included."""
        return len(self.encode(*(record if record is not None else self.defaults())))

    def from_message(self, msg) -> tuple:
        """A Record of a message object's fields (tests, tools; reads attributes by path)."""
        vals = []
        for lf in self.leaves:
            v = msg
            for p in lf.path:
                v = getattr(v, p)
            if lf.kind in ("array", "seq", "strseq"):
                v = tuple(v.tolist()) if hasattr(v, "tolist") else tuple(v)  # numpy / array.array: plain values
            vals.append(v)
        return self.Record(*vals)

    def to_message(self, record: Sequence, msg_class):
        """A message object with the Record's values (tests, tools)."""
        msg = msg_class()
        for lf, v in zip(self.leaves, record):
            obj = msg
            for p in lf.path[:-1]:
                obj = getattr(obj, p)
            if lf.kind in ("array", "seq"):
                v = [bool(x) for x in v] if lf.code == "?" else [float(x) for x in v] if lf.code in "fd" else \
                    [int(x) for x in v]
            elif lf.kind == "strseq":
                v = list(v)
            setattr(obj, lf.path[-1], v)
        return msg

    def describe(self, record: Optional[tuple] = None) -> List[Tuple[str, int, int]]:
        """(field, payload offset, bytes) of every leaf for one message (the defaults' by default)."""
        rec = record if record is not None else self.defaults()
        data = self.encode(*rec)
        _, spans, _ = self._walk(data, with_spans=True)
        return spans

    # -- the reference walker (validates everything; the slow path) ----------------------------------
    def walk(self, data) -> tuple:
        """Decode through the reference walker (no cached shape): a Record, or CodecError."""
        values, _, _ = self._walk(data)
        return self.Record(*values)

    def _err(self, data, off: int, what: str) -> CodecError:
        return CodecError(f"{self.type_name}: {what} at byte {off + 4} of the buffer (payload offset {off}); "
                          f"the buffer has {len(data)} bytes")

    def _walk(self, data, *, with_spans: bool = False):
        n = len(data)
        if n < 4:
            raise CodecError(f"{self.type_name}: buffer of {n} bytes is shorter than the 4-byte CDR encapsulation "
                             "header (truncated at byte offset 0)")
        if data[0] != 0 or data[1] != 1:
            raise CodecError(f"{self.type_name}: encapsulation {data[0]:02x} {data[1]:02x} at byte offset 0 is not "
                             "00 01 (plain CDR, little-endian), the only one this codec reads")
        mv = memoryview(data).cast("B")[4:]
        end = n - 4
        pos = 0
        values: List[Any] = []
        spans: List[Tuple[str, int, int]] = []
        shape: Optional[List[int]] = []   # None once a non-canonical encoding is seen (not cacheable)

        def need(at: int, k: int, what: str):
            if at + k > end:
                raise self._err(data, at, f"truncated: {what} needs {k} bytes, {max(0, end - at)} left")

        def read_string(at: int, what: str) -> Tuple[str, int, bool]:
            at += _pad(at, 4)
            need(at, 4, f"{what} length")
            ln = _U32.unpack_from(mv, at)[0]
            if ln == 0:                      # Fast CDR reads it as ''; not canonical
                return "", at + 4, False
            need(at + 4, ln, f"{what} of {ln} bytes (length field at payload offset {at})")
            if mv[at + 4 + ln - 1] != 0:
                raise self._err(data, at + 4 + ln - 1, f"{what}: no NUL terminator (byte {mv[at + 4 + ln - 1]:#04x})")
            raw = bytes(mv[at + 4: at + 4 + ln - 1])
            if b"\0" in raw:
                raise self._err(data, at + 4 + raw.index(b"\0"), f"{what}: NUL inside the string")
            try:
                return raw.decode("utf-8"), at + 4 + ln, True
            except UnicodeDecodeError as exc:
                raise self._err(data, at + 4 + exc.start, f"{what}: invalid UTF-8 ({exc.reason})") from None

        for lf in self.leaves:
            start = pos
            if lf.kind in ("prim", "array"):
                cnt = 1 if lf.kind == "prim" else lf.count
                pos += _pad(pos, lf.size)
                need(pos, lf.size * cnt, f"field '{lf.name}'")
                vals = struct.unpack_from(f"<{cnt}{'B' if lf.code == '?' else lf.code}", mv, pos)
                if lf.code == "?":
                    for i, b in enumerate(vals):
                        if b > 1:
                            raise self._err(data, pos + i, f"field '{lf.name}': bool byte {b:#04x} is neither 0 nor 1")
                    vals = tuple(b == 1 for b in vals)
                start = pos
                pos += lf.size * cnt
                values.append(vals[0] if lf.kind == "prim" else tuple(vals))
            elif lf.kind == "string":
                s, newpos, canonical = read_string(pos, f"string '{lf.name}'")
                start = pos + _pad(pos, 4)
                pos = newpos
                values.append(s)
                if shape is not None:
                    shape = shape + [len(s.encode("utf-8"))] if canonical else None
            elif lf.kind == "seq":
                pos += _pad(pos, 4)
                start = pos
                need(pos, 4, f"sequence '{lf.name}' count")
                cnt = _U32.unpack_from(mv, pos)[0]
                pos += 4
                if cnt:
                    pos += _pad(pos, lf.size)
                    if cnt > (end - pos) // lf.size:
                        raise self._err(data, start, f"sequence '{lf.name}': count {cnt} of {lf.size}-byte elements "
                                                     f"does not fit in the {max(0, end - pos)} bytes left")
                    vals = struct.unpack_from(f"<{cnt}{'B' if lf.code == '?' else lf.code}", mv, pos)
                    if lf.code == "?":
                        for i, b in enumerate(vals):
                            if b > 1:
                                raise self._err(data, pos + i, f"sequence '{lf.name}': bool byte {b:#04x}")
                        vals = tuple(b == 1 for b in vals)
                    pos += lf.size * cnt
                else:
                    vals = ()
                values.append(tuple(vals))
                if shape is not None:
                    shape = shape + [cnt]
            else:  # strseq
                pos += _pad(pos, 4)
                start = pos
                need(pos, 4, f"string sequence '{lf.name}' count")
                cnt = _U32.unpack_from(mv, pos)[0]
                if cnt > (end - pos - 4) // 4:  # every string takes at least its 4-byte length
                    raise self._err(data, pos, f"string sequence '{lf.name}': count {cnt} does not fit in the "
                                               f"{max(0, end - pos - 4)} bytes left")
                pos += 4
                items = []
                canonical_all = True
                for i in range(cnt):
                    s, pos, canonical = read_string(pos, f"string {i} of '{lf.name}'")
                    canonical_all &= canonical
                    items.append(s)
                values.append(tuple(items))
                if shape is not None:
                    shape = shape + [pos - start] if canonical_all else None
            spans.append((lf.name, start, pos - start))
        trailing = end - pos
        if trailing > self.max_trailing:
            raise self._err(data, pos, f"wrong length: the message ends here and {trailing} more bytes follow "
                                       f"(at most {self.max_trailing} accepted)")
        if with_spans:
            return values, spans, shape
        return values, tuple(shape) if shape is not None else None, pos

    def _slow(self, data) -> tuple:
        """Walk, then remember the buffer's shape so the next one like it takes the fast path."""
        values, shape, _ = self._walk(data)
        if shape is not None:
            if len(self._dec_shapes) >= _MAX_SHAPES:
                self._dec_shapes.clear()
            self._dec_shapes[len(data)] = self._decode_entry(shape)
        return self.Record(*values)

    # -- compiled shapes -----------------------------------------------------------------------------
    def _formats(self, shape: Sequence[int], decode: bool) -> str:
        """The struct format of the whole buffer (header included) for one shape."""
        fmt = ["<xBxx"] if not decode else ["<4x"]
        pos = 0
        it = iter(shape)
        for lf in self.leaves:
            if lf.kind in ("prim", "array"):
                p = _pad(pos, lf.size)
                cnt = 1 if lf.kind == "prim" else lf.count
                code = "B" if (decode and lf.code == "?") else lf.code
                fmt.append(f"{p}x{cnt}{code}")
                pos += p + lf.size * cnt
            elif lf.kind == "string":
                ln = next(it)
                p = _pad(pos, 4)
                fmt.append(f"{p}xI{ln}s" + ("B" if decode else "x"))
                pos += p + 4 + ln + 1
            elif lf.kind == "seq":
                cnt = next(it)
                p = _pad(pos, 4)
                pos += p + 4
                p2 = _pad(pos, lf.size) if cnt else 0
                if decode:
                    fmt.append(f"{p}xI{p2}x{lf.size * cnt}s")
                else:
                    fmt.append(f"{p}xI{p2}x{cnt}{lf.code}")
                pos += p2 + lf.size * cnt
            else:  # strseq: one block, count + strings
                ln = next(it)
                p = _pad(pos, 4)
                fmt.append(f"{p}x{ln}s")
                pos += p + ln
        return "".join(fmt)

    def _decode_entry(self, shape: Sequence[int]) -> tuple:
        unpack = struct.Struct(self._formats(shape, decode=True)).unpack_from
        expected, elements = [], []
        it = iter(shape)
        for lf in self.leaves:
            if lf.kind == "string":
                expected.append(next(it) + 1)
            elif lf.kind == "seq":
                cnt = next(it)
                expected.append(cnt)
                elements.append(struct.Struct(f"<{cnt}{'B' if lf.code == '?' else lf.code}").unpack)
            elif lf.kind == "strseq":
                next(it)
        return (unpack, *expected, *elements)

    def _encode_pack(self, shape: tuple):
        if len(self._enc_shapes) >= _MAX_SHAPES:
            self._enc_shapes.clear()
        p = self._enc_shapes[shape] = struct.Struct(self._formats(shape, decode=False)).pack
        return p

    # -- string-sequence blocks ------------------------------------------------------------------------
    def _strseq_decode(self, i: int, block: bytes) -> tuple:
        """A string-sequence block (count + strings, starting 4-aligned) -> tuple of str; _Mismatch
        when the block is not exactly one well-formed sequence (the caller falls back to the walker)."""
        memo = self._memo[i]
        got = memo.get(block)
        if got is not None:
            return got
        n = len(block)
        if n < 4:
            raise _Mismatch
        cnt = _U32.unpack_from(block, 0)[0]
        pos, items = 4, []
        for _ in range(cnt):
            pos += _pad(pos, 4)
            if pos + 4 > n:
                raise _Mismatch
            ln = _U32.unpack_from(block, pos)[0]
            if ln == 0 or pos + 4 + ln > n or block[pos + 4 + ln - 1] != 0:
                raise _Mismatch
            raw = block[pos + 4: pos + 3 + ln]
            if b"\0" in raw:
                raise _Mismatch
            try:
                items.append(raw.decode("utf-8"))
            except UnicodeDecodeError:
                raise _Mismatch from None
            pos += 4 + ln
        if pos != n:
            raise _Mismatch
        out = tuple(items)
        if len(memo) >= _MAX_MEMO:
            memo.clear()
        memo[bytes(block)] = out
        return out

    @staticmethod
    def _strseq_encode(items) -> bytes:
        """A string sequence as its block: uint32 count, each string 4-aligned (relative to the
        block's start, which the layout keeps 4-aligned)."""
        parts = [_U32.pack(len(items))]
        pos = 4
        for s in items:
            b = s.encode("utf-8")
            if b"\0" in b:
                raise ValueError("NUL inside a string")
            p = _pad(pos, 4)
            parts.append(b"\0" * p + _U32.pack(len(b) + 1) + b + b"\0")
            pos += p + 4 + len(b) + 1
        return b"".join(parts)

    # -- code generation ---------------------------------------------------------------------------
    def _build(self) -> None:
        """Generate ``_decode`` and ``_encode`` for this type (see the module's text)."""
        ns: Dict[str, Any] = {"_R": self.Record, "_shapes": self._dec_shapes, "_slow": self._slow,
                              "_Mismatch": _Mismatch, "_strseq": self._strseq_decode,
                              "_strseq_enc": self._strseq_encode, "_packs": self._enc_shapes,
                              "_make_pack": self._encode_pack, "_bad": self._bad_values, "_struct_error": struct.error}
        # decode: positions of each leaf's items in the unpacked tuple are shape-independent
        out_exprs, len_checks, bool_items, nul_items = [], [], [], []
        t = 0
        exp_i, elem_i = 1, 1 + sum(1 for lf in self.leaves if lf.kind in ("string", "seq"))
        for i, lf in enumerate(self.leaves):
            if lf.kind == "prim":
                if lf.code == "?":
                    bool_items.append(t)
                    out_exprs.append(f"t[{t}] == 1")
                else:
                    out_exprs.append(f"t[{t}]")
                t += 1
            elif lf.kind == "array":
                if lf.code == "?":
                    bool_items.extend(range(t, t + lf.count))
                    out_exprs.append("(" + "".join(f"t[{t + j}] == 1, " for j in range(lf.count)) + ")")
                else:
                    out_exprs.append(f"t[{t}:{t + lf.count}]")
                t += lf.count
            elif lf.kind == "string":
                len_checks.append(f"t[{t}] != e[{exp_i}]")
                len_checks.append(f"b'\\0' in t[{t + 1}]")
                exp_i += 1
                nul_items.append(t + 2)
                out_exprs.append(f"t[{t + 1}].decode()")
                t += 3
            elif lf.kind == "seq":
                len_checks.append(f"t[{t}] != e[{exp_i}]")
                exp_i += 1
                if lf.code == "?":
                    out_exprs.append(f"_bools(e[{elem_i}](t[{t + 1}]))")
                else:
                    out_exprs.append(f"e[{elem_i}](t[{t + 1}])")
                elem_i += 1
                t += 2
            else:
                out_exprs.append(f"_strseq({i}, t[{t}])")
                t += 1
        checks = list(len_checks)
        if bool_items:
            checks.append("(" + " | ".join(f"t[{j}]" for j in bool_items) + ") > 1")
        if nul_items:
            checks.append(" | ".join(f"t[{j}]" for j in nul_items))
        lines = ["def _decode(data):",
                 "    e = _shapes.get(len(data))",
                 "    if e is None or data[0] != 0 or data[1] != 1:",
                 "        return _slow(data)",
                 "    t = e[0](data)"]
        if checks:
            lines += [f"    if {' or '.join(checks)}:", "        return _slow(data)"]
        lines += ["    try:",
                  f"        return _R({', '.join(out_exprs)})",
                  "    except (UnicodeDecodeError, _Mismatch):",
                  "        return _slow(data)"]
        ns["_bools"] = _bools_checked
        # encode (locals start with '_': a ROS field name cannot, so none is shadowed)
        params, pre, shape_parts, args, len_checks = [], [], [], ["1"], []
        for i, lf in enumerate(self.leaves):
            v = lf.name
            ns[f"_D{i}"] = lf.default
            params.append(f"{v}=_D{i}")
            if lf.kind == "prim":
                args.append(v)
            elif lf.kind == "array":
                len_checks.append(f"_len({v}) != {lf.count}")
                args.append(f"*{v}")
            elif lf.kind == "string":
                pre.append(f"_b{i} = {v}.encode()")
                len_checks.append(f"b'\\0' in _b{i}")
                shape_parts.append(f"_len(_b{i})")
                args += [f"_len(_b{i}) + 1", f"_b{i}"]
            elif lf.kind == "seq":
                pre.append(f"_n{i} = _len({v})")
                shape_parts.append(f"_n{i}")
                args += [f"_n{i}", f"*{v}"]
            else:
                ns[f"_B{i}"] = self._strseq_encode(lf.default)
                pre.append(f"_b{i} = _B{i} if {v} is _D{i} else _strseq_enc({v})")
                shape_parts.append(f"_len(_b{i})")
                args.append(f"_b{i}")
        ns["_len"] = len
        key = "(" + "".join(f"{s}, " for s in shape_parts) + ")"
        elines = [f"def _encode({', '.join(params)}):", "    try:"]
        elines += [f"        {x}" for x in pre]
        if len_checks:
            elines += [f"        if {' or '.join(len_checks)}:", "            raise _struct_error('array length or NUL')"]
        elines += [f"        _k = {key}",
                   "        _p = _packs.get(_k)",
                   "        if _p is None:",
                   "            _p = _make_pack(_k)",
                   f"        return _p({', '.join(args)})",
                   "    except (_struct_error, TypeError, AttributeError, OverflowError, ValueError) as _exc:",
                   f"        raise _bad(({''.join(lf.name + ', ' for lf in self.leaves)}), _exc) from None"]
        src = "\n".join(lines) + "\n\n" + "\n".join(elines) + "\n"
        self._source = src
        exec(compile(src, f"<rabbit_runtime.codec {self.type_name}>", "exec"), ns)  # noqa: S102 (generated above)
        self._decode, self._encode = ns["_decode"], ns["_encode"]

    def _bad_values(self, values: tuple, exc: Exception) -> CodecError:
        """Why ``encode`` failed, naming the field (the slow path of encode's error)."""
        for lf, v in zip(self.leaves, values):
            where = f"{self.type_name}: field '{lf.name}'"
            if lf.kind in ("prim", "array", "seq"):
                if lf.kind == "prim":
                    items = [v]
                else:
                    try:
                        items = list(v)
                    except TypeError:
                        return CodecError(f"{where}: expected a sequence, got {type(v).__name__}")
                    if lf.kind == "array" and len(items) != lf.count:
                        return CodecError(f"{where}: expected {lf.count} elements, got {len(items)}")
                for x in items:
                    bad = _check_prim(lf.code, x)
                    if bad:
                        return CodecError(f"{where}: {bad}")
            elif lf.kind == "string":
                bad = _check_str(v, "str")
                if bad:
                    return CodecError(f"{where}: {bad}")
            else:
                try:
                    items = list(v)
                except TypeError:
                    return CodecError(f"{where}: expected a sequence of str, got {type(v).__name__}")
                for x in items:
                    bad = _check_str(x, "str elements")
                    if bad:
                        return CodecError(f"{where}: {bad}")
        return CodecError(f"{self.type_name}: cannot encode these values ({type(exc).__name__}: {exc})")

    def __repr__(self) -> str:
        return f"Codec({self.type_name!r}, fields={len(self.leaves)})"


class _Mismatch(Exception):
    """Internal: a buffer does not have the cached shape (decode falls back to the walker)."""


def _bools_checked(vals: tuple) -> tuple:
    if any(b > 1 for b in vals):
        raise _Mismatch
    return tuple(b == 1 for b in vals)


def _check_str(x, expected: str) -> str:
    """Why ``x`` cannot be a CDR string ("" if it can): not a str, not UTF-8, a NUL inside."""
    if not isinstance(x, str):
        return f"expected {expected}, got {type(x).__name__}"
    try:
        x.encode("utf-8")
    except UnicodeEncodeError as e:
        return f"not encodable as UTF-8 ({e.reason})"
    if "\0" in x:
        return f"a CDR string cannot hold NUL (at index {x.index(chr(0))})"
    return ""


def _check_prim(code: str, x) -> str:
    if code in _INT_RANGE:
        try:
            iv = x.__index__()
        except (AttributeError, TypeError):
            return f"expected an integer, got {type(x).__name__} {x!r}"
        lo, hi = _INT_RANGE[code]
        if not lo <= iv <= hi:
            return f"{iv} is outside [{lo}, {hi}]"
    elif code in "fd":
        try:
            float(x)
        except (TypeError, ValueError):
            return f"expected a float, got {type(x).__name__} {x!r}"
        if code == "f":
            try:
                struct.pack("<f", x)
            except (OverflowError, struct.error):
                return f"{x!r} does not fit a float32"
    return ""


# ---- registry -----------------------------------------------------------------------------------------
_CODECS: Dict[tuple, Codec] = {}


def codec_for(type_or_class, *, defaults: Optional[Mapping[str, Any]] = None) -> Codec:
    """The (shared) codec of a type: 'pkg/msg/Name', 'pkg/Name' or a generated message class
    (whose field lists are then derived from it if not known)."""
    if isinstance(type_or_class, str):
        name = _full_name(type_or_class)
    else:
        specs = spec_of_class(type_or_class)
        name = next(iter(specs))
        for k, v in specs.items():
            SPECS.setdefault(k, v)
    key = (name, tuple(sorted((k, tuple(v) if isinstance(v, (list, tuple)) else v)
                              for k, v in (defaults or {}).items())))
    c = _CODECS.get(key)
    if c is None:
        c = _CODECS[key] = Codec(name, defaults=defaults)
    return c


def joint_state_codec(names: Optional[Iterable[str]] = None) -> Codec:
    """sensor_msgs/JointState as the graph uses it: ``name`` defaults to the 7 joint names of
    rabbit_description (``base_x`` ... ``right_knee``), encoded once and spliced in as bytes."""
    if names is None:
        from rabbit_description.urdf import JOINT_NAMES
        names = JOINT_NAMES
    return codec_for("sensor_msgs/msg/JointState", defaults={"name": tuple(names)})
