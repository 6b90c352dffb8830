"""Real rabbit_msgs / sensor_msgs messages for the recording tests (rclpy serialisation, no node),
and ``decode_as_rosbag2``: the ``rosbag2`` metadata record decoded as rosbag2 Jazzy decodes it."""
import math

import pytest
import yaml

from rabbit_control.recording.qos import KEYS


def sample_messages(n):
    """(topic, type, message) triples covering every rabbit_msgs type and JointState."""
    from rabbit_msgs.msg import (ContactState, GaitPhase, HybridState, HzdStatus, MotorCommand, PlantState,
                                 Push, RawSensors)
    from sensor_msgs.msg import JointState

    out = []
    for k in range(n):
        sec, nsec = divmod(k * 1_500_000, 1_000_000_000)
        js = JointState(name=["base_x", "left_hip"], position=[0.01 * k, -0.0], velocity=[math.pi, 1e-300],
                        effort=[float("nan")] if k % 7 == 0 else [])
        js.header.stamp.sec, js.header.stamp.nanosec = sec, nsec
        raw = RawSensors(cycle=k, torso_counts=-k, boom_surge_counts=2**31 - 1 - k)
        raw.joint_counts[:] = [k, -k, 8191, -8192]
        raw.contact[:] = [k % 2 == 0, True]
        cmd = MotorCommand(cycle=k, mode=MotorCommand.MODE_WALK)
        cmd.effort[:] = [1.0 / (k + 1), -2.5, 1e-17 * k, -0.0]
        cmd.header.stamp.sec, cmd.header.stamp.nanosec = sec, nsec
        hs = HybridState(cycle=k, stance_leg=k % 2, theta=0.1 * math.sin(k), sigma=42.0 + k, valid=True)
        hs.q[:] = [0.1 * k, 0.8, 0.05, 0.3, 0.2, -0.3, 0.4]
        ph = GaitPhase(cycle=k, phase=1 + k % 2, step=k // 3, reason=f"touchdown, theta {0.19 + k:.2f} rad ✓")
        hz = HzdStatus(cycle=k, gait="seed_0.75", s=k / n)
        hz.y[:] = [1e-3 * k, 0, 0, -1e-3 * k]
        pl = PlantState(cycle=k, events=["impact left"] if k % 5 == 0 else [])
        pl.normal_force[:] = [300.5 + k, 0.0]
        cs = ContactState(cycle=k)
        cs.bounces[:] = [k, 2 * k]
        push = Push(duration=0.2)
        push.force.x = 50.0
        out += [("/rabbit/sim/joint_states", "sensor_msgs/msg/JointState", js),
                ("/rabbit/hw/sensors", "rabbit_msgs/msg/RawSensors", raw),
                ("/rabbit/hw/command", "rabbit_msgs/msg/MotorCommand", cmd),
                ("/rabbit/state", "rabbit_msgs/msg/HybridState", hs),
                ("/rabbit/phase", "rabbit_msgs/msg/GaitPhase", ph),
                ("/rabbit/hzd/status", "rabbit_msgs/msg/HzdStatus", hz),
                ("/rabbit/sim/plant", "rabbit_msgs/msg/PlantState", pl),
                ("/rabbit/contacts", "rabbit_msgs/msg/ContactState", cs),
                ("/rabbit/sim/push", "rabbit_msgs/msg/Push", push)]
    return out


@pytest.fixture
def messages():
    return sample_messages(40)


# ---- the rosbag2 metadata record, as rosbag2 (jazzy) decodes it ---------------------------
# rosbag2_storage/include/rosbag2_storage/yaml.hpp and rosbag2_storage/src/rosbag2_storage/qos.cpp
U64 = 2 ** 64

# rmw (jazzy) rmw/src/qos_string_conversions.c, rmw_qos_*_policy_to_str, plus "unknown",
# which rosbag2's qos.cpp encodes itself for the UNKNOWN values (lines 50-54, 70-74, ...).
POLICY_NAMES = {
    "history": {"system_default", "keep_last", "keep_all", "unknown"},
    "reliability": {"system_default", "reliable", "best_effort", "best_available", "unknown"},
    "durability": {"system_default", "transient_local", "volatile", "best_available", "unknown"},
    "liveliness": {"system_default", "automatic", "manual_by_topic", "best_available", "unknown"},
}
# yaml.hpp convert<BagMetadata>::encode (lines 257-274): the keys and their order.
BAG_KEYS = ["version", "storage_identifier", "duration", "starting_time", "message_count",
            "topics_with_message_count", "compression_format", "compression_mode", "relative_file_paths",
            "files", "custom_data", "ros_distro"]


def _u64(v, what):
    assert isinstance(v, int) and not isinstance(v, bool) and 0 <= v < U64, f"{what}: {v!r} is not a uint64"
    return v


def _str(v, what):
    assert isinstance(v, str), f"{what}: {v!r} is not a string"
    return v


def _rmw_time(v, what):
    # qos.cpp convert<rmw_time_t>::decode (lines 137-149): sec and nsec as uint64
    assert isinstance(v, dict) and set(v) == {"sec", "nsec"}, f"{what}: {v!r}"
    return _u64(v["sec"], f"{what}.sec") * 1_000_000_000 + _u64(v["nsec"], f"{what}.nsec")


def decode_qos(q, what):
    """qos.cpp convert<rclcpp::QoS>::decode (lines 167-213), version 9 (string policies)."""
    assert isinstance(q, dict), f"{what}: a QoS profile must be a map, got {q!r}"
    assert list(q) == list(KEYS), f"{what}: keys {list(q)} (encode order, qos.cpp lines 155-163)"
    for key in POLICY_NAMES:  # node[key].as<rmw_..._policy_t>() -> rmw_..._from_str(as<std::string>)
        assert _str(q[key], f"{what}.{key}") in POLICY_NAMES[key], f"{what}.{key}: {q[key]!r}"
    depth = q["depth"]  # node["depth"].as<int>() (line 198)
    assert isinstance(depth, int) and not isinstance(depth, bool) and 0 <= depth < 2 ** 31
    times = {k: _rmw_time(q[k], f"{what}.{k}") for k in ("deadline", "lifespan", "liveliness_lease_duration")}
    assert isinstance(q["avoid_ros_namespace_conventions"], bool)  # .as<bool>() (line 210)
    return q, times


def _decode_as_rosbag2(text):
    """yaml.hpp convert<BagMetadata>::decode (lines 277-307) for version 9."""
    doc = yaml.safe_load(text)
    assert isinstance(doc, dict) and list(doc) == BAG_KEYS
    assert doc["version"] == 9 and isinstance(doc["version"], int)          # as<int>
    _str(doc["storage_identifier"], "storage_identifier")
    assert set(doc["duration"]) == {"nanoseconds"}                          # convert<nanoseconds>
    _u64(doc["duration"]["nanoseconds"], "duration")
    assert set(doc["starting_time"]) == {"nanoseconds_since_epoch"}         # convert<time_point>
    _u64(doc["starting_time"]["nanoseconds_since_epoch"], "starting_time")
    _u64(doc["message_count"], "message_count")
    topics = doc["topics_with_message_count"]
    assert isinstance(topics, list)                                          # IsSequence (line 182)
    for i, t in enumerate(topics):
        assert list(t) == ["topic_metadata", "message_count"]               # encode order (152-154)
        _u64(t["message_count"], f"topic {i} message_count")
        tm = t["topic_metadata"]
        assert list(tm) == ["name", "type", "serialization_format", "offered_qos_profiles",
                            "type_description_hash"]                          # encode order (110-121)
        for k in ("name", "type", "serialization_format", "type_description_hash"):
            _str(tm[k], f"topic {i} {k}")
        qos = tm["offered_qos_profiles"]
        # version >= 9: decode_for_version<std::vector<rclcpp::QoS>> (yaml.hpp 130-132), which returns
        # false, and so throws TypedBadConversion, for anything but a sequence (qos.cpp 263-265).
        assert isinstance(qos, list), f"topic {tm['name']}: offered_qos_profiles is {type(qos).__name__}"
        for j, q in enumerate(qos):
            decode_qos(q, f"topic {tm['name']} profile {j}")
    _str(doc["compression_format"], "compression_format")
    _str(doc["compression_mode"], "compression_mode")
    assert all(isinstance(p, str) for p in doc["relative_file_paths"])
    for f in doc["files"]:                                                   # convert<FileInformation>
        assert list(f) == ["path", "starting_time", "duration", "message_count"]
        _str(f["path"], "files.path")
        _u64(f["starting_time"]["nanoseconds_since_epoch"], "files.starting_time")
        _u64(f["duration"]["nanoseconds"], "files.duration")
        _u64(f["message_count"], "files.message_count")
    custom = doc["custom_data"]  # as<unordered_map<string, string>>: a null node decodes as empty
    assert custom is None or (isinstance(custom, dict) and all(isinstance(v, str) for v in custom.values()))
    _str(doc["ros_distro"], "ros_distro")
    return doc




@pytest.fixture
def decode_as_rosbag2():
    """A function: serialized_metadata text -> the decoded map, asserting what rosbag2 requires."""
    return _decode_as_rosbag2
