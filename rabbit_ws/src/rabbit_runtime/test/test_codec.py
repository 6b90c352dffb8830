"""rabbit_runtime.codec against rclpy's own CDR (Fast DDS through rclpy.serialization), field for field.

The oracle is rclpy: ``serialize_message`` of a message built from the same values, and
``deserialize_message`` of our bytes. ``serialize_message`` leaves uninitialised memory in
alignment padding and may end with unused bytes (its buffer is sized by Fast DDS's
estimate), so "the same bytes" is checked as: every byte where the two differ is one of
ours that is zero *and* a byte rclpy's deserialiser ignores (flipping it in rclpy's buffer
changes no field); rclpy's extra tail is ignored by its deserialiser too. A typed
publisher's wire data has zeroed padding and the exact length: there the bytes must be
identical, plus the zero padding DDS adds between processes
(test_wire_bytes_between_processes_are_ours_and_a_typed_node_reads_ours).
"""
from __future__ import annotations

import importlib
import math
import os
import re
import struct
import subprocess
import sys
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message

from rabbit_description.errors import RabbitError
from rabbit_description.urdf import JOINT_NAMES
from rabbit_runtime import codec as codec_mod
from rabbit_runtime.codec import CONTROL_PATH_TYPES, SPECS, CodecError, codec_for, joint_state_codec, spec_of_class

INT_RANGES = {"uint8": (0, 2**8 - 1), "int8": (-2**7, 2**7 - 1), "uint16": (0, 2**16 - 1),
              "int16": (-2**15, 2**15 - 1), "uint32": (0, 2**32 - 1), "int32": (-2**31, 2**31 - 1),
              "uint64": (0, 2**64 - 1), "int64": (-2**63, 2**63 - 1), "octet": (0, 255)}
SPECIAL_FLOATS = (math.nan, math.inf, -math.inf, 1.7976931348623157e308, -1.7976931348623157e308, -0.0,
                  5e-324, 2.2250738585072014e-308, 1.0 / 3.0)
NON_ASCII = "θ̇ → café, 歩行, 🦿 ü\u200b"


def msg_class(type_name: str):
    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def leaf_fields(cls, prefix=()):
    """(flattened name, attribute path, type string) of every leaf, from the generated class alone."""
    out = []
    for name, t in cls.get_fields_and_field_types().items():
        path = prefix + (name,)
        if "/" in t and "<" not in t and "[" not in t:
            pkg, typ = t.split("/")
            out += leaf_fields(getattr(importlib.import_module(f"{pkg}.msg"), typ), path)
        else:
            out.append(("_".join(path), path, t))
    return out


def element(t: str):
    m = re.match(r"^(.+)\[(\d+)\]$", t)
    if m:
        return "array", m.group(1), int(m.group(2))
    m = re.match(r"^sequence<(.+)>$", t)
    if m:
        return "seq", m.group(1), None
    return "scalar", t, None


def build(cls, values: dict):
    """A message of ``cls`` with the given leaf values (set through rclpy's own setters)."""
    msg = cls()
    for name, path, t in leaf_fields(cls):
        obj = msg
        for p in path[:-1]:
            obj = getattr(obj, p)
        v = values[name]
        kind, base, _ = element(t)
        if kind != "scalar":
            v = [float(x) for x in v] if base == "double" else [bool(x) for x in v] if base == "boolean" else \
                list(v) if base == "string" else [int(x) for x in v]
        setattr(obj, path[-1], v)
    return msg


def norm(v):
    """Comparable form: floats by their bits (NaN == NaN of the same payload; -0.0 != 0.0)."""
    if isinstance(v, (float, np.floating)):
        return ("f", struct.pack("<d", float(v)))
    if isinstance(v, (bool, np.bool_)):
        return ("b", bool(v))
    if isinstance(v, (int, np.integer)):
        return ("i", int(v))
    if isinstance(v, str):
        return ("s", v)
    return tuple(norm(x) for x in v)


def read(msg) -> dict:
    """A message's leaf values, normalised (norm)."""
    out = {}
    for name, path, _ in leaf_fields(type(msg)):
        v = msg
        for p in path:
            v = getattr(v, p)
        out[name] = norm(v if isinstance(v, (str, int, float, bool)) else tuple(v))
    return out


def read_record(codec, rec) -> dict:
    return {n: norm(v) for n, v in zip(codec.field_names, rec)}


def assert_same_bytes(codec, ours: bytes, theirs: bytes, cls) -> None:
    """Ours == rclpy's serialize_message output but for bytes rclpy's deserialiser ignores (see top)."""
    assert ours[:4] == theirs[:4] == b"\x00\x01\x00\x00"
    assert len(ours) <= len(theirs) <= len(ours) + codec.max_trailing, (len(ours), len(theirs))
    reference = read(deserialize_message(theirs, cls))
    if len(theirs) > len(ours):  # the tail is unused
        assert read(deserialize_message(theirs[:len(ours)], cls)) == reference
    for i in range(len(ours)):
        if ours[i] != theirs[i]:
            assert ours[i] == 0, f"byte {i}: ours {ours[i]:#04x}, rclpy {theirs[i]:#04x}"
            flipped = bytearray(theirs)
            flipped[i] ^= 0xFF
            assert read(deserialize_message(bytes(flipped), cls)) == reference, \
                f"byte {i} differs ({ours[i]:#04x} vs {theirs[i]:#04x}) and is not padding"


def check_round_trip(codec, cls, values: dict) -> bytes:
    """Every direction for one set of values; returns our bytes."""
    msg = build(cls, values)
    theirs = serialize_message(msg)
    ours = codec.encode(**values)
    assert isinstance(ours, bytes)
    assert_same_bytes(codec, ours, theirs, cls)
    expected = read(msg)
    assert read(deserialize_message(ours, cls)) == expected            # rclpy reads ours
    assert read_record(codec, codec.decode(theirs)) == expected         # we read rclpy's
    assert read_record(codec, codec.decode(ours)) == expected           # and ours (fast path once seen)
    assert read_record(codec, codec.walk(theirs)) == expected           # the reference walker agrees
    assert codec.encode(*codec.decode(ours)) == ours                    # a Record encodes back
    return ours


def codec_of(type_name: str):
    return joint_state_codec() if type_name == "sensor_msgs/msg/JointState" else codec_for(type_name)


# ---- strategies from the generated classes' field types ----------------------------------------------
TEXT = st.text(alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=40)


def scalar_strategy(t: str):
    if t in INT_RANGES:
        lo, hi = INT_RANGES[t]
        return st.integers(lo, hi)
    if t == "boolean":
        return st.booleans()
    if t == "double":
        return st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(SPECIAL_FLOATS))
    if t == "string":
        return TEXT
    raise AssertionError(f"no strategy for {t}")


def values_strategy(cls):
    fields = {}
    for name, _, t in leaf_fields(cls):
        kind, base, n = element(t)
        s = scalar_strategy(base)
        fields[name] = s if kind == "scalar" else st.tuples(*[s] * n) if kind == "array" else \
            st.lists(s, max_size=9).map(tuple)
    return st.fixed_dictionaries(fields)


# ---- the layout is the generated classes' -------------------------------------------------------------
@pytest.mark.parametrize("type_name", CONTROL_PATH_TYPES)
def test_field_lists_are_the_generated_classes(type_name):
    derived = spec_of_class(msg_class(type_name))
    for name, fields in derived.items():
        assert SPECS[name] == fields, name
    assert codec_of(type_name).field_names == tuple(n for n, _, _ in leaf_fields(msg_class(type_name)))


def test_documented_sizes_are_the_codecs():
    table = {}
    for line in codec_mod.__doc__.splitlines():
        m = re.match(r"^(\w+)\s+(\d+)\s\s", line)
        if m:
            table[m.group(1)] = int(m.group(2))
    assert set(table) == {t.split("/")[-1] for t in CONTROL_PATH_TYPES}
    for t in CONTROL_PATH_TYPES:
        c = codec_of(t)
        rec = c.defaults()
        if t.endswith("JointState"):  # as the graph sends it: 7 names, 7 positions, 7 velocities
            rec = rec._replace(position=(0.0,) * 7, velocity=(0.0,) * 7)
        assert c.size(rec) == table[c.short_name], t
        assert len(serialize_message(c.to_message(rec, msg_class(t)))) >= table[c.short_name]


# ---- against rclpy ------------------------------------------------------------------------------------
@pytest.mark.parametrize("type_name", CONTROL_PATH_TYPES)
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_random_values_match_rclpy_both_ways(type_name, data):
    cls = msg_class(type_name)
    values = data.draw(values_strategy(cls))
    check_round_trip(codec_for(type_name), cls, values)


def edge_values(cls, which: str, k: int) -> dict:
    """Extremes: ints at 'min' or 'max', floats cycling through NaN, +-Inf, +-max, -0.0, subnormals;
    strings empty ('min') or long and non-ASCII ('max'); sequences empty ('min') or long ('max')."""
    out = {}
    for i, (name, _, t) in enumerate(leaf_fields(cls)):
        kind, base, n = element(t)

        def one(j):
            if base in INT_RANGES:
                return INT_RANGES[base][0 if which == "min" else 1]
            if base == "boolean":
                return which == "max"
            if base == "double":
                return SPECIAL_FLOATS[(i + j + k) % len(SPECIAL_FLOATS)]
            return "" if which == "min" else (NON_ASCII * 400)[: 3000 + j]

        if kind == "scalar":
            out[name] = one(0)
        elif kind == "array":
            out[name] = tuple(one(j) for j in range(n))
        else:
            out[name] = () if which == "min" else tuple(one(j) for j in range(40 if base == "string" else 1000))
    return out


@pytest.mark.parametrize("type_name", CONTROL_PATH_TYPES)
@pytest.mark.parametrize("which", ["min", "max"])
def test_edge_values_match_rclpy(type_name, which):
    cls = msg_class(type_name)
    for k in range(3):  # each float field sees every special value across the runs
        check_round_trip(codec_for(type_name), cls, edge_values(cls, which, k))


def test_cycle_and_count_extremes_survive_exactly():
    c = codec_for("rabbit_msgs/msg/RawSensors")
    for cycle in (0, 1, 2**63, 2**64 - 1):
        for counts in ((-2**31, 2**31 - 1, 0, -1), (2**31 - 1,) * 4):
            b = c.encode(cycle=cycle, joint_counts=counts, motor_counts=counts[::-1], torso_counts=-2**31,
                         boom_surge_counts=2**31 - 1, boom_pitch_counts=-1, contact=(True, False))
            m = deserialize_message(b, msg_class("rabbit_msgs/msg/RawSensors"))
            assert m.cycle == cycle and list(m.joint_counts) == list(counts) and m.torso_counts == -2**31
            d = c.decode(b)
            assert d.cycle == cycle and d.joint_counts == counts and d.motor_counts == counts[::-1]
            assert d.contact == (True, False) and d.boom_pitch_counts == -1


def test_strings_long_empty_and_non_ascii_in_every_position():
    cls = msg_class("rabbit_msgs/msg/HzdStatus")
    c = codec_for("rabbit_msgs/msg/HzdStatus")
    base = {n: c.defaults()[i] for i, n in enumerate(c.field_names)}
    for frame in ("", "x", "base", NON_ASCII):
        for gait in ("", "walk_0p75", "é" * 7, NON_ASCII * 500):  # every alignment of what follows
            check_round_trip(c, cls, {**base, "header_frame_id": frame, "gait": gait, "theta": math.nan,
                                      "y": (1.0, -math.inf, math.inf, -0.0)})
    cls = msg_class("rabbit_msgs/msg/GaitPhase")
    c = codec_for("rabbit_msgs/msg/GaitPhase")
    for reason in ("", "touchdown right, theta 0.19 rad", NON_ASCII, "r" * 100_000):
        ours = check_round_trip(c, cls, {**{n: c.defaults()[i] for i, n in enumerate(c.field_names)},
                                         "reason": reason, "step": 2**32 - 1, "cycle": 2**64 - 1})
        assert c.decode(ours).reason == reason


def test_joint_state_as_the_graph_uses_it():
    cls = msg_class("sensor_msgs/msg/JointState")
    c = joint_state_codec()
    assert c.defaults().name == tuple(JOINT_NAMES)
    pos, vel = tuple(np.linspace(-1.0, 1.0, 7)), (math.nan,) * 7  # NaN until the driver's filter is primed
    for effort in ((), tuple(range(7))):
        values = {"header_stamp_sec": 12, "header_stamp_nanosec": 999_999_999, "header_frame_id": "",
                  "name": tuple(JOINT_NAMES), "position": pos, "velocity": vel, "effort": effort}
        template = c.encode(header_stamp_sec=12, header_stamp_nanosec=999_999_999, position=np.array(pos),
                            velocity=list(vel), effort=effort)  # names from the template bytes
        assert template == check_round_trip(c, cls, values)  # names passed as a new tuple: same bytes
        assert c.encode(**{**values, "name": list(JOINT_NAMES)}) == template
        d = c.decode(template)
        assert d.name == tuple(JOINT_NAMES) and d.position == pos and all(math.isnan(x) for x in d.velocity)
        assert d.effort == tuple(float(x) for x in effort)
    other = {**values, "name": ("a", "bb", "ccc", "", "é", "ff", "g")}  # not the template: still right
    check_round_trip(c, cls, other)
    check_round_trip(c, cls, {**values, "name": (), "position": (), "velocity": (), "effort": ()})


def test_numpy_inputs_encode_like_python_ones():
    c = codec_for("rabbit_msgs/msg/HybridState")
    q = np.array([0.1, 0.7, -0.05, 3.0, 0.2, 2.9, 0.1])
    a = c.encode(cycle=np.uint64(7), stance_leg=np.uint8(1), q=q, v=-q, valid=np.bool_(True), com=np.zeros(2))
    b = c.encode(cycle=7, stance_leg=1, q=q.tolist(), v=(-q).tolist(), valid=True, com=(0.0, 0.0))
    assert a == b
    r = codec_for("rabbit_msgs/msg/RawSensors").encode(joint_counts=np.array([1, -2, 3, -4], dtype=np.int32))
    assert codec_for("rabbit_msgs/msg/RawSensors").decode(r).joint_counts == (1, -2, 3, -4)


ECHO = """
import os, sys, time, importlib, rclpy
from rclpy.qos import QoSProfile
types = sys.argv[1:]
rclpy.init()
node = rclpy.create_node("codec_echo")
qos = QoSProfile(depth=50)
keep = []
for i, t in enumerate(types):
    pkg, _, name = t.split("/")
    cls = getattr(importlib.import_module(pkg + ".msg"), name)
    pub = node.create_publisher(cls, f"/codec_test/t{i}/back", qos)
    keep.append(node.create_subscription(cls, f"/codec_test/t{i}/out", pub.publish, qos))  # typed in, typed out
parent, t_end = os.getppid(), time.monotonic() + 60
while os.getppid() == parent and time.monotonic() < t_end:
    rclpy.spin_once(node, timeout_sec=0.1)
"""


def test_wire_bytes_between_processes_are_ours_and_a_typed_node_reads_ours(ros_context):
    """Our bytes, published raw, go to another process that reads them as typed messages and sends
    them back typed; what comes back on the wire is exactly our encoding plus DDS's zero padding to
    a multiple of 4 bytes, and decodes to the values we sent (so rclpy read ours right, too)."""
    node, executor, domain = ros_context
    from rclpy.qos import QoSProfile
    qos = QoSProfile(depth=50)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    child = subprocess.Popen([sys.executable, "-c", ECHO, *CONTROL_PATH_TYPES], env=env)
    try:
        pubs, got = [], []
        for i, t in enumerate(CONTROL_PATH_TYPES):
            cls = msg_class(t)
            pubs.append(node.create_publisher(cls, f"/codec_test/t{i}/out", qos))
            got.append([])
            node.create_subscription(cls, f"/codec_test/t{i}/back", got[i].append, qos, raw=True)
        deadline = time.monotonic() + 60.0
        while any(p.get_subscription_count() < 1 for p in pubs) or \
                any(node.count_publishers(f"/codec_test/t{i}/back") < 1 for i in range(len(pubs))):
            executor.spin_once(timeout_sec=0.05)
            assert time.monotonic() < deadline and child.poll() is None, "the echo process did not connect"
        for i, t in enumerate(CONTROL_PATH_TYPES):
            cls, c = msg_class(t), codec_of(t)
            samples = [edge_values(cls, "min", 0), edge_values(cls, "max", 1),
                       {n: v for n, v in zip(c.field_names, c.defaults())}]
            for v in samples:
                ours = c.encode(**v)
                got[i].clear()
                sent = time.monotonic()
                pubs[i].publish(ours)
                deadline = sent + 30.0   # per sample: a loaded machine delays discovery and delivery
                # The echo of our bytes; a late echo of the previous sample (re-sent below while the
                # endpoints were still matching) may come first and is not ours to judge.
                while not any(w[:len(ours)] == ours for w in got[i]):
                    executor.spin_once(timeout_sec=0.05)
                    if time.monotonic() - sent > 1.0:  # lost while the endpoints were still matching
                        pubs[i].publish(ours)
                        sent = time.monotonic()
                    assert time.monotonic() < deadline, (f"{t}: no echo of our bytes within 30 s; "
                                                         f"{len(got[i])} other echoes came")
                wire = next(w for w in got[i] if w[:len(ours)] == ours)
                assert len(wire) - len(ours) <= 3 and not any(wire[len(ours):]), (t, len(ours), len(wire))
                assert len(wire) % 4 == 0 or len(wire) == len(ours)
                assert read_record(c, c.decode(wire)) == read(build(cls, v)), t
    finally:
        child.kill()
        child.wait(timeout=10)


@pytest.fixture(scope="module")
def ros_context():
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from rabbit_control.graph.domain import allocate_domain_id
    with allocate_domain_id() as domain:
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=domain)
        node = rclpy.create_node("codec_test", context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        try:
            yield node, ex, domain
        finally:
            ex.shutdown()
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)


# ---- malformed buffers ---------------------------------------------------------------------------------
def _sample_bytes(type_name: str) -> bytes:
    c = codec_of(type_name)
    v = dict(zip(c.field_names, c.defaults()))
    for n, lf in zip(c.field_names, c.leaves):
        if lf.kind == "string":
            v[n] = "abc" if n != "header_frame_id" else "f"
        elif lf.kind == "seq":
            v[n] = (1.5,) * 3
        elif lf.kind == "strseq":
            v[n] = ("impact left", "", "é") if n == "events" else v[n]
    return c.encode(**v)


def assert_codec_error(c, data, *words):
    with pytest.raises(CodecError) as info:
        c.decode(data)
    e = info.value
    assert isinstance(e, RabbitError) and isinstance(e, ValueError)
    text = str(e)
    assert c.type_name in text and "offset" in text, text
    for w in words:
        assert w in text, text
    return text


@pytest.mark.parametrize("type_name", CONTROL_PATH_TYPES)
def test_every_truncation_and_every_extra_length_is_refused_with_type_and_offset(type_name):
    c = codec_of(type_name)
    good = _sample_bytes(type_name)
    c.decode(good)  # cached: the fast path must not accept a wrong buffer either
    for n in range(len(good)):
        assert_codec_error(c, good[:n])
        assert_codec_error(c, bytearray(good[:n]))
    assert c.decode(good + b"\0" * c.max_trailing) == c.decode(good)  # serialize_message's slack
    text = assert_codec_error(c, good + b"\0" * (c.max_trailing + 1), "wrong length")
    assert f"payload offset {len(good) - 4}" in text
    assert_codec_error(c, good + bytes(300))


@pytest.mark.parametrize("type_name", CONTROL_PATH_TYPES)
def test_encapsulation_other_than_cdr_little_endian_is_refused(type_name):
    c = codec_of(type_name)
    good = _sample_bytes(type_name)
    for head in (b"\x00\x00", b"\x00\x03", b"\x00\x07", b"\x01\x01"):
        assert_codec_error(c, head + good[2:], "encapsulation")


@pytest.mark.parametrize("type_name", [t for t in CONTROL_PATH_TYPES if "boolean" in str(SPECS[t])])
def test_a_bool_byte_other_than_0_or_1_is_refused_naming_the_field(type_name):
    c = codec_of(type_name)
    good = _sample_bytes(type_name)
    c.decode(good)
    for name, off, size in c.describe(c.decode(good)):
        lf = c.leaves[c.field_names.index(name)]
        if lf.kind in ("prim", "array") and lf.code == "?":
            for j in range(size):
                bad = bytearray(good)
                bad[4 + off + j] = 2
                assert_codec_error(c, bytes(bad), name, "bool")


def test_strings_without_nul_with_bad_utf8_or_impossible_lengths_are_refused():
    c = codec_for("rabbit_msgs/msg/GaitPhase")
    good = c.encode(reason="abc")
    c.decode(good)
    bad = bytearray(good)
    bad[-1] = ord("x")  # the NUL
    assert_codec_error(c, bytes(bad), "NUL", "reason")
    bad = bytearray(good)
    bad[-3] = 0xFF  # invalid UTF-8 (rclpy would hand back replacement characters)
    assert_codec_error(c, bytes(bad), "UTF-8", "reason")
    bad = bytearray(good)
    bad[-3] = 0  # a NUL inside (rclpy would cut the string there)
    assert_codec_error(c, bytes(bad), "NUL inside", "reason")
    for length in (5, 2**31, 2**32 - 1):
        bad = bytearray(good)
        bad[-8:-4] = struct.pack("<I", length)
        assert_codec_error(c, bytes(bad), "truncated")
    # a zero length is the empty string, as Fast CDR reads it
    zero = bytearray(good[:-8]) + struct.pack("<I", 0)
    assert c.decode(bytes(zero)).reason == "" and deserialize_message(bytes(zero), msg_class(c.type_name)).reason == ""
    p = codec_for("rabbit_msgs/msg/PlantState")
    good = p.encode(events=("a",))
    off = p.describe(p.decode(good))[-1][1] + 4
    for count in (2, 2**20, 2**32 - 1):
        bad = bytearray(good)
        bad[off:off + 4] = struct.pack("<I", count)
        assert_codec_error(p, bytes(bad), "events")
    j = joint_state_codec()
    good = j.encode(position=(1.0,) * 7)
    off = dict((n, o) for n, o, _ in j.describe(j.decode(good)))["position"] + 4
    bad = bytearray(good)
    bad[off:off + 4] = struct.pack("<I", 2**32 - 1)
    assert_codec_error(j, bytes(bad), "position", "does not fit")


@pytest.mark.parametrize("type_name", CONTROL_PATH_TYPES)
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_corrupted_buffers_are_refused_or_read_exactly_as_rclpy_reads_them(type_name, data):
    """Random byte changes: the codec raises CodecError, or it returns what rclpy's deserialiser
    returns for the same bytes (never something else)."""
    c, cls = codec_of(type_name), msg_class(type_name)
    good = bytearray(_sample_bytes(type_name))
    c.decode(bytes(good))
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(good) - 1))
        good[i] = data.draw(st.integers(0, 255))
    if data.draw(st.booleans()):
        good = good[:data.draw(st.integers(0, len(good)))]
    try:
        got = c.decode(bytes(good))
    except CodecError as exc:
        assert c.type_name in str(exc)
        return
    assert read_record(c, got) == read(deserialize_message(bytes(good), cls))
    assert read_record(c, c.walk(bytes(good))) == read_record(c, got)


def test_values_that_cannot_be_encoded_are_refused_naming_the_field():
    c = codec_for("rabbit_msgs/msg/RawSensors")
    cases = [({"cycle": 2**64}, "cycle"), ({"cycle": -1}, "cycle"), ({"torso_counts": 2**31}, "torso_counts"),
             ({"joint_counts": (1, 2, 3)}, "joint_counts"), ({"joint_counts": (1, 2, 3, 4, 5)}, "joint_counts"),
             ({"joint_counts": (1, 2, 3), "motor_counts": (1, 2, 3, 4, 5)}, "joint_counts"),
             ({"cycle": 1.5}, "cycle"), ({"header_frame_id": 3}, "header_frame_id"),
             ({"header_frame_id": "\ud800"}, "header_frame_id"), ({"contact": (True,)}, "contact")]
    for kwargs, field in cases:
        with pytest.raises(CodecError, match=re.escape(f"'{field}'")) as info:
            c.encode(**kwargs)
        assert c.type_name in str(info.value)
    m = codec_for("rabbit_msgs/msg/MotorCommand")
    with pytest.raises(CodecError, match="effort"):
        m.encode(effort=(1.0, "x", 2.0, 3.0))
    with pytest.raises(CodecError, match="mode"):
        m.encode(mode=256)
    with pytest.raises(CodecError, match="events"):
        codec_for("rabbit_msgs/msg/PlantState").encode(events=("ok", 5))
    with pytest.raises(CodecError, match="events"):
        codec_for("rabbit_msgs/msg/PlantState").encode(events=("ok", "a\x00b"))
    with pytest.raises(CodecError, match="'reason'.*NUL"):
        codec_for("rabbit_msgs/msg/GaitPhase").encode(reason="a\x00b")
    with pytest.raises(TypeError):
        m.encode(not_a_field=1)


def test_fast_path_and_walker_agree_and_shapes_are_recompiled_when_lengths_change():
    c = codec_for("rabbit_msgs/msg/HzdStatus")
    seen = []
    for gait in ("walk_0p75", "walk_0p50", "w", "walk_1p00", "", "walk_0p75"):
        b = c.encode(gait=gait, cycle=len(seen))
        assert c.decode(b) == c.walk(b) and c.decode(b).gait == gait
        seen.append(b)
    # same total length, different split between the two strings: the length checks catch it
    a = c.encode(header_frame_id="abcd", gait="")
    b = c.encode(header_frame_id="", gait="abcd")
    assert len(a) == len(b)
    assert (c.decode(a).header_frame_id, c.decode(b).gait, c.decode(a).gait) == ("abcd", "abcd", "")


def test_the_codec_imports_and_runs_without_rclpy_or_message_packages():
    code = ("import sys\n"
            "for m in ('rclpy', 'rabbit_msgs', 'sensor_msgs', 'std_msgs', 'rosgraph_msgs', 'builtin_interfaces'):\n"
            "    sys.modules[m] = None\n"
            "from rabbit_runtime.codec import codec_for, joint_state_codec\n"
            "c = codec_for('rabbit_msgs/msg/MotorCommand')\n"
            "b = c.encode(cycle=5, effort=(1.0, 2.0, 3.0, 4.0), mode=2)\n"
            "assert c.decode(b).effort == (1.0, 2.0, 3.0, 4.0)\n"
            "j = joint_state_codec()\n"
            "assert j.decode(j.encode(position=(0.0,) * 7)).name[0] == 'base_x'\n"
            "print('ok')\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
