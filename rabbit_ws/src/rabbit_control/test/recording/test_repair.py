"""`rabbit replay FILE --repair OUT`: an old-format, damaged or unfinished bag becomes a complete one."""
import io
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap.writer import CompressionType, IndexType, Writer
from rclpy.serialization import serialize_message

from rabbit_control.cli import main
from rabbit_control.errors import RecordingError
from rabbit_control.recording.qos import QosProfile, dump_qos_profiles
from rabbit_control.recording.reader import BagReader
from rabbit_control.recording.repair import repair
from rabbit_control.recording.schema import message_definition, type_hash
from rabbit_control.recording.writer import BagWriter

RESOURCES = Path(__file__).parent / "resources" / "rosbag2"
TOPICS = {"/rabbit/hw/command": "rabbit_msgs/msg/MotorCommand", "/rabbit/state": "rabbit_msgs/msg/HybridState"}


def _old_format_bag(path, n_cycles, *, close=True):
    """A bag as this project's writer made it before the fix: the rosbag2 record (version 9)
    with each topic's offered_qos_profiles as the channel's *string*, which rosbag2 Jazzy
    refuses; Schema and Channel records only inside the chunks. Returns the messages."""
    from rabbit_msgs.msg import HybridState, MotorCommand
    f = open(path, "wb")
    w = Writer(f, chunk_size=8 * 1024, compression=CompressionType.ZSTD, index_types=IndexType.ALL)
    w.start(profile="ros2", library="rabbit_control.recording; mcap-python/1.6.0")
    w.add_metadata("rabbit_graph", {"mode": "lockstep", "node_parameters": "{}"})
    qos = dump_qos_profiles([QosProfile.offered()])
    ids = {}
    for name, type_name in TOPICS.items():
        d = message_definition(type_name)
        sid = w.register_schema(type_name, d.encoding, d.text.encode())
        ids[name] = w.register_channel(name, "cdr", sid, {"offered_qos_profiles": qos,
                                                         "topic_type_hash": type_hash(type_name)})
    written = []
    for k in range(n_cycles):
        for topic, msg in (("/rabbit/hw/command", MotorCommand(cycle=k)), ("/rabbit/state", HybridState(cycle=k))):
            data = serialize_message(msg)
            w.add_message(ids[topic], log_time=1000 + k * 1_500_000, data=data, publish_time=k * 1_500_000,
                          sequence=k + 1)
            written.append((topic, 1000 + k * 1_500_000, k * 1_500_000, data, k + 1))
    if close:
        old = {"version": 9, "storage_identifier": "mcap", "duration": {"nanoseconds": (n_cycles - 1) * 1_500_000},
               "starting_time": {"nanoseconds_since_epoch": 1000}, "message_count": len(written),
               "topics_with_message_count": [
                   {"topic_metadata": {"name": n, "type": t, "serialization_format": "cdr",
                                       "offered_qos_profiles": qos, "type_description_hash": type_hash(t)},
                    "message_count": n_cycles} for n, t in TOPICS.items()],
               "compression_format": "", "compression_mode": "", "relative_file_paths": [path.name],
               "files": [], "custom_data": {"site": "lab"}, "ros_distro": "jazzy"}
        w.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(old, sort_keys=False)})
        w.finish()
    else:
        w.flush()
    f.close()
    return written


def _chunks(raw):
    return sorted(make_reader(io.BytesIO(raw)).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)


def _read(path):
    return [(m.topic, m.log_time_ns, m.publish_time_ns, m.data, m.sequence) for m in BagReader(path).messages()]


def test_an_old_format_bag_is_rewritten_with_rosbag2_jazzys_metadata_and_nothing_lost(tmp_path, capsys, decode_as_rosbag2):
    src, out = tmp_path / "old.mcap", tmp_path / "fixed.mcap"
    written = _old_format_bag(src, 600)
    with pytest.raises(AssertionError, match="offered_qos_profiles is str"):
        decode_as_rosbag2(BagReader(src).metadata["rosbag2"]["serialized_metadata"])
    assert main(["replay", str(src), "--info"]) == 0
    assert "the rosbag2 record's offered_qos_profiles are strings" in capsys.readouterr().out
    assert main(["replay", str(src), "--repair", str(out)]) == 0
    text = capsys.readouterr().out
    assert "kept:   1200 messages on 2 topics" in text and "lost:   nothing" in text
    assert "offered_qos_profiles as a string" in text
    assert _read(out) == written  # every message, with its times and sequence number
    r = BagReader(out)
    doc = decode_as_rosbag2(r.metadata["rosbag2"]["serialized_metadata"])
    assert doc["custom_data"] == {"site": "lab"} and doc["ros_distro"] == "jazzy" and doc["message_count"] == 1200
    assert r.metadata["rabbit_graph"] == {"mode": "lockstep", "node_parameters": "{}"}
    for name, info in r.topics.items():
        assert info.qos_profiles == (QosProfile.offered(),) and info.type_hash == type_hash(TOPICS[name])
    assert r.chunk_compressions == {"zstd"} and r.has_message_indexes


def test_a_damaged_unfinished_bag_keeps_every_intact_chunk_and_lists_what_was_lost(tmp_path, capsys, decode_as_rosbag2):
    src, out = tmp_path / "killed.mcap", tmp_path / "fixed.mcap"
    full = tmp_path / "full.mcap"
    written = _old_format_bag(full, 2000)
    raw = full.read_bytes()
    chunks = _chunks(raw)
    hit, cut = chunks[3], chunks[-4]
    data = bytearray(raw[:cut.chunk_start_offset + 50])  # no summary, no rosbag2 record
    at = hit.chunk_start_offset + hit.chunk_length // 2
    data[at:at + 64] = bytes(64)
    src.write_bytes(bytes(data))
    kept = [m for m in written if not (hit.message_start_time <= m[1] <= hit.message_end_time)
            and m[1] < cut.message_start_time]
    assert main(["replay", str(src), "--repair", str(out)]) == 1  # something was lost
    text = capsys.readouterr().out
    assert f"lost:   {src}: at byte {hit.chunk_start_offset}" in text
    assert f"lost chunk at byte {hit.chunk_start_offset}: log time" in text
    assert f"{src}: at byte {cut.chunk_start_offset}" in text and "truncated" in text
    assert "no rosbag2 metadata record" in text
    assert _read(out) == kept
    r = BagReader(out)  # no recovery needed any more
    decode_as_rosbag2(r.metadata["rosbag2"]["serialized_metadata"])
    assert r.metadata["rabbit_graph"]["mode"] == "lockstep"
    assert not r.damage and r.message_count == len(kept)


def test_repair_refuses_to_overwrite(tmp_path):
    src = tmp_path / "a.mcap"
    _old_format_bag(src, 10)
    with pytest.raises(RecordingError, match="exists"):
        repair(src, src)
    (tmp_path / "b.mcap").write_bytes(b"x")
    with pytest.raises(RecordingError, match=f"{tmp_path / 'b.mcap'}: exists"):
        repair(src, tmp_path / "b.mcap")


def test_a_rosbag2_version_8_bag_becomes_version_9_with_its_topics_and_qos(tmp_path, decode_as_rosbag2):
    src = RESOURCES / "bag_with_topics_and_service_events" / "bag_with_topics_and_service_events.mcap"
    out = tmp_path / "v9.mcap"
    res = repair(src, out)
    assert not res.lost_anything and res.kept == {t: i.message_count for t, i in BagReader(src).topics.items()
                                                  if i.message_count} | {"/events/write_split": 0}
    old, new = BagReader(src), BagReader(out)
    assert [(m.topic, m.log_time_ns, m.data) for m in new.messages()] == \
        [(m.topic, m.log_time_ns, m.data) for m in old.messages()]
    doc = decode_as_rosbag2(new.metadata["rosbag2"]["serialized_metadata"])
    assert doc["ros_distro"] == "" and doc["message_count"] == 10  # kept as rosbag2 had it
    for t, info in old.topics.items():
        assert new.topics[t].qos_profiles == info.qos_profiles and new.topics[t].type_hash == info.type_hash
        assert new.topics[t].schema_text == info.schema_text
    assert new.chunk_compressions == {""}  # as the source (rosbag2's default: uncompressed)


def test_attachments_are_carried_over(tmp_path):
    src, out = tmp_path / "att.mcap", tmp_path / "out.mcap"
    with BagWriter(src) as w:
        w.add_topic("/x", "std_msgs/msg/Empty")
        w.add_attachment("calibration.yaml", "text/yaml", b"k: 1\n", log_time_ns=5)
    res = repair(src, out)
    assert res.attachments == 1
    (a,) = list(BagReader(out).attachments())
    assert (a.name, a.media_type, a.data, a.log_time) == ("calibration.yaml", "text/yaml", b"k: 1\n", 5)
