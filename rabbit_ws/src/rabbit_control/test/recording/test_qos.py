"""offered_qos_profiles as rosbag2 Jazzy (metadata version 9) writes and reads it."""
import pytest
import yaml
from rclpy.duration import Duration
from rclpy.qos import (QoSDurabilityPolicy, QoSHistoryPolicy, QoSLivelinessPolicy, QoSProfile,
                       QoSReliabilityPolicy)

from rabbit_control.errors import RecordingError
from rabbit_control.recording.qos import INFINITE_NS, KEYS, QosProfile, dump_qos_profiles, parse_qos_profiles

# rosbag2's own fixture (ros2/rosbag2 PR #1476): a keep-last-1 reliable volatile profile.
ROSBAG2_TEXT = ("- history: keep_last\n  depth: 1\n  reliability: reliable\n  durability: volatile\n"
                "  deadline:\n    sec: 0\n    nsec: 0\n  lifespan:\n    sec: 0\n    nsec: 0\n"
                "  liveliness: system_default\n  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n"
                "  avoid_ros_namespace_conventions: false")


def test_dump_is_byte_identical_to_rosbag2s_layout():
    assert dump_qos_profiles([QosProfile(depth=1)]) == ROSBAG2_TEXT


def test_every_key_rosbag2_requires_is_written_in_its_order():
    doc = yaml.safe_load(dump_qos_profiles([QosProfile.offered(), QosProfile(reliability="best_effort")]))
    assert [list(d) for d in doc] == [list(KEYS)] * 2
    assert doc[0]["deadline"] == {"sec": 9223372036, "nsec": 854775807}  # RMW_DURATION_INFINITE


def test_parse_inverts_dump():
    profiles = [QosProfile.offered("best_effort", "transient_local"),
                QosProfile(history="keep_all", depth=0, deadline_ns=1_500_000, lifespan_ns=3_000_000_001)]
    assert parse_qos_profiles(dump_qos_profiles(profiles)) == profiles


def test_older_integer_policies_are_read():
    v8 = ROSBAG2_TEXT.replace("keep_last", "1").replace("reliable", "2").replace("volatile", "1") \
        .replace("system_default", "3")
    p = parse_qos_profiles(v8)[0]
    assert (p.history, p.reliability, p.durability, p.liveliness) == ("keep_last", "best_effort",
                                                                       "transient_local", "manual_by_topic")


def test_from_an_rclpy_profile():
    rp = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=5, reliability=QoSReliabilityPolicy.BEST_EFFORT,
                    durability=QoSDurabilityPolicy.TRANSIENT_LOCAL, liveliness=QoSLivelinessPolicy.AUTOMATIC,
                    deadline=Duration(seconds=2, nanoseconds=5), lifespan=Duration(nanoseconds=INFINITE_NS))
    p = QosProfile.from_rclpy(rp)
    assert (p.history, p.depth, p.reliability, p.durability, p.liveliness) == (
        "keep_last", 5, "best_effort", "transient_local", "automatic")
    assert p.deadline_ns == 2_000_000_005 and p.lifespan_ns == INFINITE_NS
    assert p.to_dict()["deadline"] == {"sec": 2, "nsec": 5}


def test_bad_profiles_are_refused_with_the_key_named():
    with pytest.raises(RecordingError, match="reliability"):
        QosProfile(reliability="sometimes")
    with pytest.raises(RecordingError, match="lacks depth"):
        parse_qos_profiles("- history: keep_last\n")
    with pytest.raises(RecordingError, match="list"):
        parse_qos_profiles("history: keep_last")
