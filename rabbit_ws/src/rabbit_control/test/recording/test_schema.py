"""The ros2msg schema text and the RIHS01 type hash, as rosbag2 (Jazzy) records them."""
import ctypes
import json
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_share_directory

from rabbit_control.errors import RecordingError
from rabbit_control.recording.schema import (DELIMITER, message_definition, msg_field_names, type_hash,
                                             type_name_of)

SEP = "\n" + "=" * 80 + "\n"


def _msg_file(type_name):
    pkg, _, name = type_name.split("/")
    return (Path(get_package_share_directory(pkg)) / "msg" / f"{name}.msg").read_text()


def test_schema_is_the_msg_text_then_each_dependency_after_an_80_equals_line():
    d = message_definition("sensor_msgs/msg/JointState")
    assert d.name == "sensor_msgs/msg/JointState" and d.encoding == "ros2msg"
    blocks = d.text.split(SEP)
    assert blocks[0] == _msg_file("sensor_msgs/msg/JointState")
    assert [b.split("\n", 1)[0] for b in blocks[1:]] == ["MSG: std_msgs/Header", "MSG: builtin_interfaces/Time"]
    assert blocks[1].split("\n", 1)[1] == _msg_file("std_msgs/msg/Header")
    assert blocks[2].split("\n", 1)[1] == _msg_file("builtin_interfaces/msg/Time")
    assert len(DELIMITER) == 81


def test_dependencies_are_expanded_once_depth_first_in_sorted_order():
    # Push references geometry_msgs/Vector3 and std_msgs/Header; Header references Time.
    text = message_definition("rabbit_msgs/Push").text
    heads = [b.split("\n", 1)[0] for b in text.split(SEP)[1:]]
    assert heads == ["MSG: geometry_msgs/Vector3", "MSG: std_msgs/Header", "MSG: builtin_interfaces/Time"]
    # HybridState names std_msgs/Header only once although it has many fields
    assert message_definition("rabbit_msgs/msg/HybridState").text.count("MSG: std_msgs/Header") == 1


def _compiled_hash(lib_name, symbol):
    class TypeHash(ctypes.Structure):  # rosidl_type_hash_t
        _fields_ = [("version", ctypes.c_uint8), ("value", ctypes.c_uint8 * 32)]
    lib = ctypes.CDLL(lib_name)
    fn = getattr(lib, symbol)
    fn.restype = ctypes.POINTER(TypeHash)
    fn.argtypes = [ctypes.c_void_p]
    h = fn(None).contents
    return f"RIHS{h.version:02d}_" + bytes(h.value).hex()


@pytest.mark.parametrize("type_name,lib,symbol", [
    ("sensor_msgs/msg/JointState", "libsensor_msgs__rosidl_generator_c.so",
     "sensor_msgs__msg__JointState__get_type_hash"),
    ("rabbit_msgs/msg/MotorCommand", "librabbit_msgs__rosidl_generator_c.so",
     "rabbit_msgs__msg__MotorCommand__get_type_hash"),
])
def test_type_hash_is_the_one_the_compiled_type_support_reports(type_name, lib, symbol):
    assert type_hash(type_name) == _compiled_hash(lib, symbol)


def test_type_name_of_a_generated_class():
    from rabbit_msgs.msg import GaitPhase
    from sensor_msgs.msg import JointState
    assert type_name_of(JointState) == "sensor_msgs/msg/JointState"
    assert type_name_of(GaitPhase()) == "rabbit_msgs/msg/GaitPhase"


def test_unknown_package_or_type_is_a_recording_error_naming_it():
    with pytest.raises(RecordingError, match="no_such_pkg"):
        message_definition("no_such_pkg/msg/Thing")
    with pytest.raises(RecordingError, match="NoSuchType"):
        message_definition("std_msgs/msg/NoSuchType")
    with pytest.raises(RecordingError, match="pkg/msg/Type"):
        message_definition("not a type")


def test_field_names_leave_out_constants_comments_and_bounds():
    text = "uint8 A = 1\nuint8 B=2\nstring<=8 name  # comment = x\nfloat64[<=3] dims\n# int32 gone\nint32 x 5\n"
    assert msg_field_names(text) == ["name", "dims", "x"]


def test_a_definition_edited_after_the_build_is_refused(tmp_path, monkeypatch):
    share = tmp_path / "share"
    (share / "ament_index" / "resource_index" / "packages").mkdir(parents=True)
    (share / "ament_index" / "resource_index" / "packages" / "stale_msgs").write_text("")
    (share / "stale_msgs" / "msg").mkdir(parents=True)
    (share / "stale_msgs" / "msg" / "Thing.msg").write_text("float64 a\nfloat64 b_added_later\n")
    desc = {"type_description_msg": {"type_description": {"type_name": "stale_msgs/msg/Thing",
                                                          "fields": [{"name": "a"}]}},
            "type_hashes": [{"type_name": "stale_msgs/msg/Thing", "hash_string": "RIHS01_" + "0" * 64}]}
    (share / "stale_msgs" / "msg" / "Thing.json").write_text(json.dumps(desc))
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))
    with pytest.raises(RecordingError, match="b_added_later.*rebuild"):
        message_definition("stale_msgs/msg/Thing")
    assert type_hash("stale_msgs/msg/Thing") == "RIHS01_" + "0" * 64
