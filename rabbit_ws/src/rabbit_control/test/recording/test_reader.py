"""Reading recordings: damage is a clear error (file, offset) or, on recovery, every intact chunk
(test_recovery.py for the details); topics of unknown types are skipped with a warning."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from mcap.reader import make_reader
from rclpy.serialization import deserialize_message, serialize_message

from rabbit_control.errors import RecordingError
from rabbit_control.recording.reader import BagReader, UnknownTypeWarning
from rabbit_control.recording.schema import MessageDefinition
from rabbit_control.recording.writer import BagWriter


def _commands(path, n, **options):
    from rabbit_msgs.msg import MotorCommand
    with BagWriter(path, **options) as w:
        w.add_topic("/rabbit/hw/command", "rabbit_msgs/msg/MotorCommand")
        for k in range(n):
            m = MotorCommand(cycle=k)
            m.effort[:] = [k, -k, 0.5 * k, 1.0]
            w.write("/rabbit/hw/command", serialize_message(m), k * 1_500_000, k * 1_500_000,
                    now_s=k * 0.01)  # a chunk every 100 messages
    with open(path, "rb") as f:
        return make_reader(f).get_summary().chunk_indexes


def test_truncated_file_is_an_error_naming_file_and_offset(tmp_path):
    path = tmp_path / "cut.mcap"
    chunks = _commands(path, 1000)
    cut = chunks[5].chunk_start_offset + 10  # inside the sixth chunk
    path.write_bytes(path.read_bytes()[:cut])
    with pytest.raises(RecordingError) as err:
        BagReader(path)
    msg = str(err.value)
    assert str(path) in msg and f"at byte {chunks[5].chunk_start_offset}" in msg and "truncated" in msg
    assert "recover" in msg


def test_recovery_reads_every_complete_chunk_before_the_cut(tmp_path):
    from rabbit_msgs.msg import MotorCommand
    path = tmp_path / "cut.mcap"
    chunks = _commands(path, 1000)
    path.write_bytes(path.read_bytes()[:chunks[5].chunk_start_offset + 10])
    r = BagReader(path, recover=True)
    cycles = [deserialize_message(m.data, MotorCommand).cycle for m in r.messages()]
    last_intact = chunks[4].message_end_time // 1_500_000  # cycle of the fifth chunk's last message
    assert cycles == list(range(last_intact + 1)) and len(cycles) >= 400  # five chunks, in order
    assert r.topics["/rabbit/hw/command"].message_count == len(cycles)
    assert len(r.damage) == 1 and r.damage[0].offset == chunks[5].chunk_start_offset


def test_a_corrupted_chunk_is_detected_by_its_crc(tmp_path):
    path = tmp_path / "bad.mcap"
    chunks = _commands(path, 600, compression="none")
    data = bytearray(path.read_bytes())
    target = chunks[3]
    data[target.chunk_start_offset + target.chunk_length - 20] ^= 0xFF  # a byte of message data
    path.write_bytes(bytes(data))
    with pytest.raises(RecordingError, match=f"at byte {target.chunk_start_offset}.*corrupt"):
        BagReader(path)
    r = BagReader(path, recover=True)
    assert r.damage[0].offset == target.chunk_start_offset
    assert r.message_count == sum(1 for _ in r.messages()) and r.message_count >= 300


def test_not_an_mcap_file_and_missing_path(tmp_path):
    (tmp_path / "x.mcap").write_bytes(b"hello world, not mcap")
    with pytest.raises(RecordingError, match="not an MCAP file"):
        BagReader(tmp_path / "x.mcap")
    with pytest.raises(RecordingError, match="no such file"):
        BagReader(tmp_path / "nothing.mcap")


def test_topic_of_unknown_type_is_skipped_with_a_warning_naming_topic_and_type(tmp_path):
    from std_msgs.msg import String
    path = tmp_path / "mixed.mcap"
    with BagWriter(path) as w:
        w.add_topic("/chatter", "std_msgs/msg/String")
        w.add_topic("/odd", "odd_msgs/msg/Thing", definition=MessageDefinition(
            "odd_msgs/msg/Thing", "ros2idl", "module odd_msgs { };"), topic_type_hash="")
        w.write("/chatter", serialize_message(String(data="hi")), 1, 1)
        w.write("/odd", b"\x00\x01\x00\x00\x00\x00\x00\x00", 2, 2)
    r = BagReader(path)
    assert r.undecodable() == {"/odd": "schema encoding ros2idl, not ros2msg"}
    with pytest.warns(UnknownTypeWarning) as caught:
        got = [(m.topic, obj.data) for m, obj in r.decoded()]
    assert got == [("/chatter", "hi")]
    (w,) = caught
    assert "topic /odd of type odd_msgs/msg/Thing is skipped" in str(w.message) and str(path) in str(w.message)
    assert w.filename == __file__  # the warning points at the caller, not into the reader
    assert "/odd" in r.skipped_topics and "ros2idl" in r.skipped_topics["/odd"]
    assert [m.topic for m in r.messages()] == ["/chatter", "/odd"]  # raw bytes are still there


def test_a_ros2msg_schema_that_does_not_parse_is_an_unknown_type_too(tmp_path):
    path = tmp_path / "bad_schema.mcap"
    with BagWriter(path) as w:
        w.add_topic("/bad", "odd_msgs/msg/Broken", definition=MessageDefinition(
            "odd_msgs/msg/Broken", "ros2msg", "int32[[[ x"), topic_type_hash="")
        w.write("/bad", b"\x00\x01\x00\x00\x00\x00\x00\x00", 2, 2)
    r = BagReader(path)
    with pytest.warns(UnknownTypeWarning, match="topic /bad of type odd_msgs/msg/Broken is skipped: its ros2msg "
                                                "schema does not parse"):
        assert list(r.decoded()) == []


def test_the_cli_prints_the_unknown_type_warning_on_stderr(tmp_path, capsys):
    from rabbit_control.cli import main
    path = tmp_path / "odd.mcap"
    with BagWriter(path) as w:
        w.add_topic("/odd", "odd_msgs/msg/Thing", definition=MessageDefinition(
            "odd_msgs/msg/Thing", "ros2idl", "module odd_msgs { };"), topic_type_hash="")
    assert main(["replay", str(path), "--info"]) == 0
    out = capsys.readouterr().out
    assert "/odd" in out and "odd_msgs/msg/Thing" in out and "cannot be decoded: schema encoding ros2idl" in out


def test_a_rosbag2_directory_is_read_through_its_metadata(tmp_path):
    import yaml
    bag = tmp_path / "bag"
    bag.mkdir()
    _commands(bag / "bag_0.mcap", 50)
    meta = BagReader(bag / "bag_0.mcap").rosbag2_metadata
    (bag / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": meta}))
    r = BagReader(bag)
    assert r.topics["/rabbit/hw/command"].message_count == 50


WRITER = textwrap.dedent("""
    import sys, time
    from rclpy.serialization import serialize_message
    from rabbit_msgs.msg import MotorCommand
    from rabbit_control.recording.writer import BagWriter
    w = BagWriter(sys.argv[1], flush_period_s=1.0)
    w.add_topic("/rabbit/hw/command", "rabbit_msgs/msg/MotorCommand")
    t0 = time.monotonic()
    k = 0
    while True:
        now = time.monotonic()
        m = MotorCommand(cycle=k)
        t_ns = int((now - t0) * 1e9)
        w.write("/rabbit/hw/command", serialize_message(m), t_ns, t_ns, now_s=now)
        print(k, t_ns, flush=True)
        k += 1
        time.sleep(max(0.0, t0 + k * 1.5e-3 - time.monotonic()))  # 667 Hz
""")


def test_a_writer_killed_mid_run_loses_at_most_the_last_second(tmp_path):
    from rabbit_msgs.msg import MotorCommand
    path = tmp_path / "killed.mcap"
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(path)], stdout=subprocess.PIPE, text=True,
                            env=os.environ.copy())
    last = None
    try:
        deadline = time.monotonic() + 30
        for line in proc.stdout:
            last = tuple(int(x) for x in line.split())
            if last[1] >= 2.6e9 or time.monotonic() > deadline:
                break
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait()
    assert last is not None and last[1] >= 2.6e9
    with pytest.raises(RecordingError, match="truncated"):
        BagReader(path)
    r = BagReader(path, recover=True)
    got = [(deserialize_message(m.data, MotorCommand).cycle, m.log_time_ns) for m in r.messages()]
    assert [c for c, _ in got] == list(range(len(got)))  # the intact prefix, no gap
    lost_s = (last[1] - got[-1][1]) / 1e9
    assert lost_s <= 1.0 + 0.1, f"lost {lost_s:.3f} s of recording"
