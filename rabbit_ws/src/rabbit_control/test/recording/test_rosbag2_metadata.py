"""The ``rosbag2`` metadata record, decoded as rosbag2 Jazzy decodes it; rosbag2's own bags read.

``ros2 bag info/play FILE.mcap`` decodes the record strictly (rosbag2_storage_mcap
mcap_storage.cpp ``read_metadata``: ``YAML::convert<BagMetadata>::decode``, nothing
caught), so ``decode_as_rosbag2`` (conftest.py) follows rosbag2_storage/include/
rosbag2_storage/yaml.hpp and rosbag2_storage/src/rosbag2_storage/qos.cpp (branch jazzy)
field by field, with the C++ type each field is read as.

The fixtures under resources/rosbag2/ are rosbag2's own test bags, copied unchanged from
ros2/rosbag2 (jazzy); rosbag2 is licensed under the Apache License 2.0 (resources/rosbag2/
NOTICE.md).
"""
from pathlib import Path

import yaml
from mcap.reader import make_reader
from rclpy.serialization import serialize_message

from rabbit_control.recording.qos import INFINITE_NS, QosProfile, parse_qos_profiles
from rabbit_control.recording.reader import BagReader
from rabbit_control.recording.writer import NO_MESSAGE_START_NS, BagWriter

RESOURCES = Path(__file__).parent / "resources" / "rosbag2"
def _record(path):
    with open(path, "rb") as f:
        recs = [m for m in make_reader(f).iter_metadata() if m.name == "rosbag2"]
    assert len(recs) == 1
    return recs[0].metadata["serialized_metadata"]


PROFILES = {
    "/rabbit/hw/command": [QosProfile.offered()],
    "/clock": [QosProfile.offered("best_effort")],
    "/rabbit/cmd/gait": [QosProfile(history="keep_all", depth=0, durability="transient_local",
                                    deadline_ns=1_500_000, lifespan_ns=3_000_000_001,
                                    liveliness="manual_by_topic", liveliness_lease_duration_ns=2)],
    "/two": [QosProfile(), QosProfile.offered("best_effort", "transient_local")],
}


def test_the_rosbag2_record_decodes_as_rosbag2_jazzy_decodes_it(tmp_path, decode_as_rosbag2):
    from rabbit_msgs.msg import MotorCommand
    path = tmp_path / "run.mcap"
    types = {"/rabbit/hw/command": "rabbit_msgs/msg/MotorCommand", "/clock": "rosgraph_msgs/msg/Clock",
             "/rabbit/cmd/gait": "std_msgs/msg/String", "/two": "std_msgs/msg/Empty"}
    with BagWriter(path, custom_data={"robot": "RABBIT", "n": "3"}) as w:
        for name, type_name in types.items():
            w.add_topic(name, type_name, PROFILES[name])
        for k in range(5):
            w.write("/rabbit/hw/command", serialize_message(MotorCommand(cycle=k)), 10 + k, 9 + k)
    doc = decode_as_rosbag2(_record(path))
    assert (doc["storage_identifier"], doc["relative_file_paths"], doc["ros_distro"]) == ("mcap", ["run.mcap"], "jazzy")
    assert (doc["starting_time"]["nanoseconds_since_epoch"], doc["duration"]["nanoseconds"], doc["message_count"]) \
        == (10, 4, 5)
    assert doc["custom_data"] == {"robot": "RABBIT", "n": "3"}
    assert (doc["compression_format"], doc["compression_mode"]) == ("", "")  # chunk compression is MCAP's own
    assert doc["files"] == [{"path": "run.mcap", "starting_time": {"nanoseconds_since_epoch": 10},
                             "duration": {"nanoseconds": 4}, "message_count": 5}]
    by_name = {t["topic_metadata"]["name"]: t for t in doc["topics_with_message_count"]}
    gait = by_name["/rabbit/cmd/gait"]["topic_metadata"]["offered_qos_profiles"][0]
    assert gait["history"] == "keep_all" and gait["durability"] == "transient_local"
    assert gait["deadline"] == {"sec": 0, "nsec": 1_500_000} and gait["lifespan"] == {"sec": 3, "nsec": 1}
    assert by_name["/rabbit/hw/command"]["topic_metadata"]["offered_qos_profiles"][0]["deadline"] == \
        {"sec": 9223372036, "nsec": 854775807}  # RMW_DURATION_INFINITE (rmw/time.h)
    with open(path, "rb") as f:
        channels = {c.topic: c for c in make_reader(f).get_summary().channels.values()}
    for name, t in by_name.items():
        tm = t["topic_metadata"]
        assert tm["type"] == types[name] and tm["serialization_format"] == "cdr"
        assert tm["type_description_hash"] == channels[name].metadata["topic_type_hash"]
        # The channel keeps the string form (mcap_storage.cpp: serialize_rclcpp_qos_vector), the same profiles.
        text = channels[name].metadata["offered_qos_profiles"]
        assert isinstance(text, str) and yaml.safe_load(text) == tm["offered_qos_profiles"]
        assert parse_qos_profiles(text) == PROFILES[name]
        assert [QosProfile.from_dict(q) for q in tm["offered_qos_profiles"]] == PROFILES[name]
    assert {n: t["message_count"] for n, t in by_name.items()} == {
        "/rabbit/hw/command": 5, "/clock": 0, "/rabbit/cmd/gait": 0, "/two": 0}


def test_a_bag_without_messages_has_rosbag2s_unset_starting_time(tmp_path, decode_as_rosbag2):
    path = tmp_path / "empty.mcap"
    with BagWriter(path) as w:
        w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
    doc = decode_as_rosbag2(_record(path))
    # SequentialWriter::init_metadata: starting_time = time_point(nanoseconds::max()), never lowered
    assert doc["starting_time"]["nanoseconds_since_epoch"] == NO_MESSAGE_START_NS == 2 ** 63 - 1
    assert doc["duration"]["nanoseconds"] == 0 and doc["message_count"] == 0
    assert doc["files"][0]["starting_time"]["nanoseconds_since_epoch"] == NO_MESSAGE_START_NS


def test_the_reader_returns_the_last_rosbag2_record_as_rosbag2_does():
    # rosbag2 writes one record when it opens a bag and one when it closes it; read_metadata
    # decodes every one in turn, so the last wins.
    path = RESOURCES / "bag_with_topics_and_service_events" / "bag_with_topics_and_service_events.mcap"
    with open(path, "rb") as f:
        assert [m.name for m in make_reader(f).iter_metadata()] == ["rosbag2", "rosbag2"]
    r = BagReader(path)
    meta = r.rosbag2_metadata
    assert meta["version"] == 8 and meta["message_count"] == 10
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert counts == {t: i.message_count for t, i in r.topics.items()}
    # version 8: the QoS is a string with rmw enum values; history 3 = unknown, durability 1/2
    q = r.topics["/test_topic1"].qos_profiles[0]
    assert (q.history, q.reliability, q.durability, q.liveliness) == ("unknown", "reliable", "volatile", "automatic")
    assert q.deadline_ns == INFINITE_NS
    assert r.topics["/test_service1/_service_event"].qos_profiles[0].durability == "transient_local"
    assert not r.damage


def test_rosbag2s_talker_bag_reads_and_decodes_with_foxy_infinities_as_rosbag2_reads_them():
    bag = RESOURCES / "talker"
    for r in (BagReader(bag / "talker.mcap"), BagReader(bag)):  # bare file and rosbag2 directory
        meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        assert {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]} == \
            {t: i.message_count for t, i in r.topics.items()}
        assert r.rosbag2_metadata is None and not r.damage and r.library == "mcap go #(devel)"
        assert [obj.data for _, obj in r.decoded(["/topic"])] == [f"Hello, world! {k}" for k in range(10)]
        # {2147483647 s, 4294967295 ns} is Fast-DDS Foxy's "infinite": rosbag2 reads it as RMW_DURATION_INFINITE
        # (qos.cpp lines 37-39, 141-147)
        q = r.topics["/topic"].qos_profiles[0]
        assert q.deadline_ns == q.lifespan_ns == q.liveliness_lease_duration_ns == INFINITE_NS
        assert r.topics["/rosout"].qos_profiles[0].lifespan_ns == 10_000_000_000
