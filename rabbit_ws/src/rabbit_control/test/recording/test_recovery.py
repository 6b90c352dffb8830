"""Recovery keeps every intact chunk, before and after damage, and says what was lost.

Each test writes a real multi-chunk recording with the project's writer (three topics at
one message per cycle, a small chunk size), records what each chunk held (read with
mcap's own reader before the damage), damages the file, and checks that every message of
every other chunk is read back in order and that the loss report names the lost chunk's
byte offset, log-time range, message counts and cycles.
"""
import struct

import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, IndexType, Writer
from rclpy.serialization import deserialize_message, serialize_message

from rabbit_control.cli import main
from rabbit_control.errors import RecordingError
from rabbit_control.recording.qos import QosProfile, dump_qos_profiles
from rabbit_control.recording.reader import BagReader
from rabbit_control.recording.schema import message_definition
from rabbit_control.recording.writer import BagWriter

PERIOD_NS = 1_500_000
TOPICS = {"/rabbit/hw/command": "rabbit_msgs/msg/MotorCommand", "/rabbit/state": "rabbit_msgs/msg/HybridState",
          "/rabbit/sim/joint_states": "sensor_msgs/msg/JointState"}


def _messages(n_cycles):
    """(topic, cdr, log_ns, cycle or None, stamp_ns) for a made-up run; joint states every 3rd cycle."""
    from rabbit_msgs.msg import HybridState, MotorCommand
    from sensor_msgs.msg import JointState
    out = []
    for k in range(n_cycles):
        t = k * PERIOD_NS
        cmd = MotorCommand(cycle=k)
        cmd.effort[:] = [0.001 * k, -0.5, 1.0 / (k + 1), 2.0]
        out.append(("/rabbit/hw/command", serialize_message(cmd), t + 1000, k, t))
        hs = HybridState(cycle=k, theta=1e-4 * k, sigma=40.0 + (k % 97))
        out.append(("/rabbit/state", serialize_message(hs), t + 2000, k, t))
        if k % 3 == 0:
            js = JointState(name=["base_x"], position=[1e-3 * k])
            js.header.stamp.sec, js.header.stamp.nanosec = divmod(t, 1_000_000_000)
            out.append(("/rabbit/sim/joint_states", serialize_message(js), t + 3000, None, t))
    return out


def _cycle(topic, data):
    from rabbit_msgs.msg import HybridState, MotorCommand
    if topic == "/rabbit/sim/joint_states":
        return None
    return deserialize_message(data, MotorCommand if topic == "/rabbit/hw/command" else HybridState).cycle


def _held(raw):
    """The chunk indexes (by offset) and the (topic, log time, data) each chunk holds, read
    with mcap's own code from the intact file."""
    import io
    from mcap.data_stream import ReadDataStream
    from mcap.records import Chunk, Message
    from mcap.stream_reader import breakup_chunk
    reader = make_reader(io.BytesIO(raw))
    summary = reader.get_summary()
    chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    topic_of = {cid: ch.topic for cid, ch in summary.channels.items()}
    held = {}
    for c in chunks:
        payload = raw[c.chunk_start_offset + 9:c.chunk_start_offset + c.chunk_length]
        chunk = Chunk.read(ReadDataStream(io.BytesIO(payload)))
        held[c.chunk_start_offset] = [(topic_of[r.channel_id], r.log_time, r.data)
                                      for r in breakup_chunk(chunk, validate_crc=True) if isinstance(r, Message)]
    return chunks, held


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    """(bytes of a ~1 MB, ~70-chunk recording, the chunk indexes, the messages of each chunk)."""
    path = tmp_path_factory.mktemp("recovery") / "run.mcap"
    with BagWriter(path, chunk_size=16 * 1024) as w:
        for name, type_name in TOPICS.items():
            w.add_topic(name, type_name)
        for topic, data, log_ns, _, _ in _messages(4000):
            w.write(topic, data, log_ns, log_ns - 1000)
    raw = path.read_bytes()
    chunks, held = _held(raw)
    assert len(chunks) > 40
    return raw, chunks, held


def _all(held, chunks, skip=()):
    return [m for c in chunks if c.chunk_start_offset not in skip for m in held[c.chunk_start_offset]]


def _read(reader):
    return [(m.topic, m.log_time_ns, m.data) for m in reader.messages()]


def _expect_loss(damage, chunk, held_msgs):
    """The damage names the chunk, its log times, per-topic counts and cycles, as the writer wrote them."""
    assert [c.offset for c in damage.chunks] == [chunk.chunk_start_offset]
    assert damage.log_range_ns == (chunk.message_start_time, chunk.message_end_time)
    line = damage.summary()
    assert f"lost chunk at byte {chunk.chunk_start_offset}" in line
    assert f"log time {chunk.message_start_time / 1e9:.3f}-{chunk.message_end_time / 1e9:.3f} s" in line
    assert f"{len(held_msgs)} messages" in line
    by_topic = {}
    for topic, log_ns, data in held_msgs:
        by_topic.setdefault(topic, []).append((log_ns, _cycle(topic, data)))
    assert {t.topic: t.messages for t in damage.topics} == {t: len(v) for t, v in by_topic.items()}
    for t in damage.topics:
        got = by_topic[t.topic]
        assert (t.first_log_ns, t.last_log_ns) == (min(x for x, _ in got), max(x for x, _ in got))
        cycles = [c for _, c in got if c is not None]
        if cycles:
            assert t.cycles == (min(cycles), max(cycles)), t
            assert f"cycles {min(cycles)}-{max(cycles)}" in str(t)
    cycles = [c for v in by_topic.values() for _, c in v if c is not None]
    assert damage.cycles == (min(cycles), max(cycles))
    assert f"cycles {min(cycles)}-{max(cycles)}" in line


def test_64_bytes_overwritten_in_a_middle_chunk_lose_that_chunk_only(bag, tmp_path):
    raw, chunks, held = bag
    target = chunks[len(chunks) // 2]
    data = bytearray(raw)
    at = target.chunk_start_offset + target.chunk_length // 2
    data[at:at + 64] = b"\xa5" * 64
    path = tmp_path / "hit.mcap"
    path.write_bytes(bytes(data))
    with pytest.raises(RecordingError) as err:
        BagReader(path)
    assert f"{path}: at byte {target.chunk_start_offset} of {len(raw)}" in str(err.value)
    r = BagReader(path, recover=True)
    assert _read(r) == _all(held, chunks, skip={target.chunk_start_offset})  # before AND after, in order
    assert r.chunk_count == len(chunks) - 1
    (d,) = r.damage
    assert d.offset == target.chunk_start_offset and d.resumed_at == target.chunk_start_offset + target.chunk_length
    _expect_loss(d, target, held[target.chunk_start_offset])
    assert sum(r.lost_messages.values()) == len(held[target.chunk_start_offset])
    assert r.topics["/rabbit/state"].message_count == sum(1 for m in _read(r) if m[0] == "/rabbit/state")


def test_a_damaged_chunk_header_is_skipped_by_the_summarys_chunk_index(bag, tmp_path):
    raw, chunks, held = bag
    target = chunks[10]
    data = bytearray(raw)
    data[target.chunk_start_offset + 1:target.chunk_start_offset + 65] = b"\xff" * 64  # its length, times...
    path = tmp_path / "header.mcap"
    path.write_bytes(bytes(data))
    r = BagReader(path, recover=True)
    assert _read(r) == _all(held, chunks, skip={target.chunk_start_offset})
    (d,) = r.damage
    assert d.resumed_at == chunks[11].chunk_start_offset
    _expect_loss(d, target, held[target.chunk_start_offset])  # from the summary and the message indexes


def test_truncated_file_with_a_damaged_chunk_keeps_every_chunk_between(bag, tmp_path):
    raw, chunks, held = bag
    hit, cut = chunks[12], chunks[50]
    data = bytearray(raw[:cut.chunk_start_offset + 200])  # no summary: the file ends inside chunk 50
    at = hit.chunk_start_offset + hit.chunk_length // 3
    data[at:at + 64] = bytes(64)
    path = tmp_path / "cut.mcap"
    path.write_bytes(bytes(data))
    r = BagReader(path, recover=True)
    assert _read(r) == _all(held, chunks[:50], skip={hit.chunk_start_offset})
    first, last = r.damage
    _expect_loss(first, hit, held[hit.chunk_start_offset])  # its message indexes follow it in the file
    assert last.offset == cut.chunk_start_offset and last.resumed_at is None and "truncated" in last.reason
    last_cycle = max(_cycle(t, d) for t, _, d in held[chunks[49].chunk_start_offset] if t == "/rabbit/state")
    assert last.cycles == (last_cycle + 1, None) and f"cycles from {last_cycle + 1} on" in last.summary()
    assert r.lost_messages is None  # no statistics to count against


def test_without_a_summary_a_chunk_whose_header_is_damaged_is_found_by_scanning(bag, tmp_path):
    raw, chunks, held = bag
    hit = chunks[7]
    data = bytearray(raw[:chunks[30].chunk_start_offset])  # cut at a chunk boundary: no summary
    data[hit.chunk_start_offset:hit.chunk_start_offset + 64] = b"\x06" + b"\x07" * 63  # opcode kept, length not
    path = tmp_path / "scan.mcap"
    path.write_bytes(bytes(data))
    r = BagReader(path, recover=True)
    assert _read(r) == _all(held, chunks[:30], skip={hit.chunk_start_offset})
    first, last = r.damage
    # Reading goes on at the chunk's message indexes, found by scanning; they say what it held.
    assert first.offset == hit.chunk_start_offset and first.resumed_at == hit.chunk_start_offset + hit.chunk_length
    _expect_loss(first, hit, held[hit.chunk_start_offset])
    assert last.offset == len(data) and "truncated" in last.reason


def test_when_nothing_says_what_a_lost_chunk_held_its_neighbours_bound_it(bag, tmp_path):
    raw, chunks, held = bag
    hit = chunks[7]
    data = bytearray(raw[:chunks[30].chunk_start_offset])
    end = hit.chunk_start_offset + hit.chunk_length
    data[hit.chunk_start_offset:hit.chunk_start_offset + 64] = b"\x06" + b"\x07" * 63  # its header
    data[end:end + hit.message_index_length] = bytes(hit.message_index_length)         # and its indexes
    path = tmp_path / "bounded.mcap"
    path.write_bytes(bytes(data))
    r = BagReader(path, recover=True)
    assert _read(r) == _all(held, chunks[:30], skip={hit.chunk_start_offset})
    first = r.damage[0]
    assert first.offset == hit.chunk_start_offset and first.resumed_at == chunks[8].chunk_start_offset
    prev_cycles = [_cycle(t, d) for t, _, d in held[chunks[6].chunk_start_offset] if t == "/rabbit/hw/command"]
    next_cycles = [_cycle(t, d) for t, _, d in held[chunks[8].chunk_start_offset] if t == "/rabbit/hw/command"]
    cmd = next(t for t in first.topics if t.topic == "/rabbit/hw/command")
    assert cmd.messages is None and cmd.cycles == (max(prev_cycles) + 1, min(next_cycles) - 1)
    assert first.messages_lost is None
    assert f"cycles {max(prev_cycles) + 1}-{min(next_cycles) - 1}" in first.summary()
    assert "log time between" in first.summary()


def test_damage_in_the_summary_section_loses_no_message(bag, tmp_path):
    raw, chunks, held = bag
    summary_start = struct.unpack_from("<Q", raw, len(raw) - 8 - 20)[0]
    data = bytearray(raw)
    data[summary_start + 200:summary_start + 264] = b"\x5a" * 64
    path = tmp_path / "summary.mcap"
    path.write_bytes(bytes(data))
    with pytest.raises(RecordingError, match=f"{path}: at byte {summary_start} .*CRC"):
        BagReader(path)
    r = BagReader(path, recover=True)
    assert _read(r) == _all(held, chunks)
    (d,) = r.damage
    assert d.in_summary and d.no_message_lost and d.messages_lost == 0 and "no message lost" in str(d)


def test_a_damaged_footer_is_read_around(bag, tmp_path):
    raw, chunks, held = bag
    data = bytearray(raw)
    data[-30:-10] = bytes(20)  # the footer's summary offsets and CRC
    path = tmp_path / "footer.mcap"
    path.write_bytes(bytes(data))
    r = BagReader(path, recover=True)
    assert _read(r) == _all(held, chunks)
    assert all(d.no_message_lost for d in r.damage) and r.damage


def test_two_damaged_chunks_are_two_spans(bag, tmp_path):
    raw, chunks, held = bag
    data = bytearray(raw)
    hits = (chunks[5], chunks[40])
    for c in hits:
        at = c.chunk_start_offset + c.chunk_length // 2
        data[at:at + 64] = bytes(64)
    path = tmp_path / "two.mcap"
    path.write_bytes(bytes(data))
    r = BagReader(path, recover=True)
    assert _read(r) == _all(held, chunks, skip={c.chunk_start_offset for c in hits})
    assert len(r.damage) == 2
    for d, c in zip(r.damage, hits):
        _expect_loss(d, c, held[c.chunk_start_offset])


def test_the_cli_says_what_was_lost(bag, tmp_path, capsys):
    raw, chunks, held = bag
    target = chunks[20]
    data = bytearray(raw)
    at = target.chunk_start_offset + 100
    data[at:at + 64] = bytes(64)
    path = tmp_path / "cli.mcap"
    path.write_bytes(bytes(data))
    assert main(["replay", str(path), "--info"]) == 2
    assert f"{path}: at byte {target.chunk_start_offset}" in capsys.readouterr().err
    assert main(["replay", str(path), "--info", "--recover"]) == 0
    out = capsys.readouterr().out
    assert f"lost chunk at byte {target.chunk_start_offset}: log time" in out
    assert "/rabbit/hw/command:" in out and "cycles" in out
    assert f"{sum(1 for _ in _all(held, chunks, skip={target.chunk_start_offset}))} in {len(chunks) - 1} chunks" in out


def _rosbag2_like(path, n_cycles):
    """A recording as libmcap/rosbag2 lays it out: Schema and Channel records only inside the
    chunks (no copy outside them), uncompressed chunks."""
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=8 * 1024, compression=CompressionType.NONE, index_types=IndexType.ALL)
        w.start(profile="ros2", library="test")
        ids = {}
        for name, type_name in TOPICS.items():
            d = message_definition(type_name)
            sid = w.register_schema(type_name, d.encoding, d.text.encode())
            ids[name] = w.register_channel(name, "cdr", sid, {
                "offered_qos_profiles": dump_qos_profiles([QosProfile()]), "topic_type_hash": ""})
        for topic, data, log_ns, _, _ in _messages(n_cycles):
            w.add_message(ids[topic], log_time=log_ns, data=data, publish_time=log_ns)
        w.finish()
    return _held(path.read_bytes())


def test_messages_whose_channel_record_was_lost_are_reported_not_dropped_silently(tmp_path):
    path = tmp_path / "rosbag2_like.mcap"
    chunks, held = _rosbag2_like(path, 1500)
    data = bytearray(path.read_bytes()[:chunks[10].chunk_start_offset])  # truncated: no summary
    first = chunks[0]
    data[first.chunk_start_offset + 200:first.chunk_start_offset + 264] = bytes(64)  # the chunk with the channels
    path.write_bytes(bytes(data))
    r = BagReader(path, recover=True)
    assert r.message_count == 0 and list(r.messages()) == []
    d = r.damage[0]
    assert d.offset == first.chunk_start_offset
    intact = _all(held, chunks[1:10])
    per_topic = {}
    for topic, _, _ in intact:
        per_topic[topic] = per_topic.get(topic, 0) + 1
    assert sorted(n for _, n, _, _ in d.orphans) == sorted(per_topic.values())
    for cid, n, _, _ in d.orphans:
        assert f"{n} intact messages dropped: their channel {cid} has no Channel record left" in str(d)
    with pytest.raises(RecordingError, match=f"{path}: at byte {first.chunk_start_offset}"):
        BagReader(path)


def test_the_writer_repeats_schemas_and_channels_outside_the_chunks_so_topics_survive(bag, tmp_path):
    raw, chunks, held = bag
    first = chunks[0]
    data = bytearray(raw[:chunks[10].chunk_start_offset])
    data[first.chunk_start_offset + 200:first.chunk_start_offset + 264] = bytes(64)
    path = tmp_path / "first.mcap"
    path.write_bytes(bytes(data))
    r = BagReader(path, recover=True)
    assert set(r.topics) == set(TOPICS)
    assert _read(r) == _all(held, chunks[:10], skip={first.chunk_start_offset})
