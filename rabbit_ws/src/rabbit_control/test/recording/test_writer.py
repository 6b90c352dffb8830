"""Recording in rosbag2's MCAP layout: round trip, and conformance read with mcap's own reader."""
import yaml
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.records import MessageIndex
from rclpy.serialization import deserialize_message, serialize_message

import pytest

from rabbit_control.errors import RecordingError
from rabbit_control.recording.qos import KEYS, QosProfile
from rabbit_control.recording.reader import BagReader
from rabbit_control.recording.schema import message_definition, type_hash
from rabbit_control.recording.verify import first_difference
from rabbit_control.recording.writer import BagWriter


def _record(path, messages, written=None, **options):
    with BagWriter(path, **options) as w:
        for topic, type_name, _ in messages:
            w.add_topic(topic, type_name)
        for k, (topic, _, msg) in enumerate(messages):
            data = serialize_message(msg)
            if written is not None:
                written.append(data)
            w.write(topic, data, 1_000_000 + 10 * k, 1_000_000 + 10 * k - 3)
        return dict(w.counts)


def test_every_message_reads_back_equal(tmp_path, messages):
    path = tmp_path / "run.mcap"
    written = []
    counts = _record(path, messages, written)
    reader = BagReader(path)
    back = list(reader.messages())
    assert len(back) == len(messages) == sum(counts.values())
    for k, ((topic, type_name, msg), m) in enumerate(zip(messages, back)):
        assert m.topic == topic
        assert (m.log_time_ns, m.publish_time_ns) == (1_000_000 + 10 * k, 1_000_000 + 10 * k - 3)
        assert m.data == written[k]  # the very bytes (CDR padding is not zeroed by rclpy)
        again = deserialize_message(m.data, type(msg))
        assert first_difference(msg, again) is None  # NaN bits and -0.0 survive too


def test_messages_decode_without_the_workspace_from_the_embedded_schemas(tmp_path, messages):
    path = tmp_path / "run.mcap"
    _record(path, messages)
    decoded = list(BagReader(path).decoded())
    assert len(decoded) == len(messages)
    for (_, _, msg), (_, obj) in zip(messages, decoded):
        assert first_difference(msg, obj) is None


def test_layout_is_rosbag2s(tmp_path, messages):
    path = tmp_path / "run.mcap"
    counts = _record(path, messages, chunk_size=4096)
    with open(path, "rb") as f:
        r = make_reader(f)
        assert r.get_header().profile == "ros2"
        s = r.get_summary()
        assert {sc.name: sc.encoding for sc in s.schemas.values()} == {
            t: "ros2msg" for _, t, _ in messages}
        for sc in s.schemas.values():
            assert sc.data.decode() == message_definition(sc.name).text
        for ch in s.channels.values():
            type_name = s.schemas[ch.schema_id].name
            assert ch.message_encoding == "cdr"
            assert set(ch.metadata) == {"offered_qos_profiles", "topic_type_hash"}
            assert ch.metadata["topic_type_hash"] == type_hash(type_name)
            for p in yaml.safe_load(ch.metadata["offered_qos_profiles"]):
                assert list(p) == list(KEYS)
            assert s.statistics.channel_message_counts[ch.id] == counts[ch.topic]
        assert s.statistics.message_count == len(messages)
        assert len(s.chunk_indexes) > 1 and all(ci.message_index_offsets for ci in s.chunk_indexes)
        meta = {m.name: m.metadata for m in r.iter_metadata()}
        # summary-driven reading in log-time order works (what `ros2 bag play` needs)
        assert [m.log_time for _, _, m in r.iter_messages(log_time_order=True)] == sorted(
            1_000_000 + 10 * k for k in range(len(messages)))
    with open(path, "rb") as f:
        assert any(isinstance(rec, MessageIndex) for rec in StreamReader(f).records)
    bag = yaml.safe_load(meta["rosbag2"]["serialized_metadata"])
    assert bag["version"] == 9 and bag["storage_identifier"] == "mcap"
    assert bag["relative_file_paths"] == ["run.mcap"]
    assert {t["topic_metadata"]["name"]: t["message_count"] for t in bag["topics_with_message_count"]} == counts
    assert bag["message_count"] == len(messages)
    assert bag["duration"]["nanoseconds"] == 10 * (len(messages) - 1)


def test_topic_qos_and_hash_are_reported_by_the_reader(tmp_path):
    path = tmp_path / "q.mcap"
    with BagWriter(path) as w:
        w.add_topic("/clock", "rosgraph_msgs/msg/Clock", QosProfile.offered("best_effort"))
    info = BagReader(path).topics["/clock"]
    assert info.type_name == "rosgraph_msgs/msg/Clock" and info.message_count == 0
    assert info.qos_profiles == (QosProfile.offered("best_effort"),)
    assert info.type_hash == type_hash("rosgraph_msgs/msg/Clock")


def test_a_chunk_is_closed_once_a_second_of_the_callers_clock(tmp_path):
    from rabbit_msgs.msg import MotorCommand
    path = tmp_path / "flush.mcap"
    data = serialize_message(MotorCommand())
    with BagWriter(path, chunk_size=1 << 30) as w:  # size never closes a chunk
        w.add_topic("/rabbit/hw/command", "rabbit_msgs/msg/MotorCommand")
        for k in range(2001):  # 3.0 s at 1.5 ms
            w.write("/rabbit/hw/command", data, k * 1_500_000, k * 1_500_000, now_s=k * 1.5e-3)
    reader = BagReader(path)
    assert reader.chunk_count == 3  # closed on the writes at 1.0005 s and 2.001 s, then by close()
    with open(path, "rb") as f:
        spans = [(c.message_end_time - c.message_start_time) / 1e9 for c in make_reader(f).get_summary().chunk_indexes]
    assert max(spans) <= 1.0 + 1.5e-3  # a chunk holds at most the period plus the sample that closed it


def test_writer_refuses_bad_input_with_clear_errors(tmp_path):
    with pytest.raises(RecordingError, match=r"\.mcap"):
        BagWriter(tmp_path / "run.bag")
    with pytest.raises(RecordingError, match="compression"):
        BagWriter(tmp_path / "a.mcap", compression="gzip")
    with BagWriter(tmp_path / "b.mcap") as w:
        with pytest.raises(RecordingError, match="before add_topic"):
            w.write("/x", b"", 0, 0)
        w.add_topic("/x", "std_msgs/msg/Empty")
        with pytest.raises(RecordingError, match="log_time_ns"):
            w.write("/x", b"\x00\x01\x00\x00", -1, 0)
        with pytest.raises(RecordingError, match="already recorded as std_msgs/msg/Empty"):
            w.add_topic("/x", "std_msgs/msg/String")
    with pytest.raises(RecordingError, match="closed"):
        w.write("/x", b"", 0, 0)
