"""`rabbit replay --verify`'s comparison: identical streams pass, the first divergence is named."""
import math

from rclpy.serialization import serialize_message

from rabbit_control.recording.reader import BagReader
from rabbit_control.recording.verify import (Verifier, compare, cycle_of, first_difference, produced_stream,
                                             recorded_outputs)
from rabbit_control.recording.writer import BagWriter


def _outputs(n):
    from rabbit_msgs.msg import ContactState, MotorCommand
    from sensor_msgs.msg import JointState
    out = []
    for k in range(n):
        sec, nsec = divmod(k * 1_500_000, 1_000_000_000)
        js = JointState(name=["base_pitch", "left_hip"], position=[0.1 * math.sin(k), 0.3])
        js.header.stamp.sec, js.header.stamp.nanosec = sec, nsec
        cmd = MotorCommand(cycle=k, mode=2)
        cmd.effort[:] = [math.sin(k), math.cos(k), 0.1 * k, -1.0]
        cmd.header.stamp.sec, cmd.header.stamp.nanosec = sec, nsec
        cs = ContactState(cycle=k)
        cs.contact[:] = [True, k > 5]
        out += [("/rabbit/joint_states", js), ("/rabbit/hw/command", cmd), ("/rabbit/contacts", cs)]
    return out


def _bag(path, pairs):
    types = {"/rabbit/joint_states": "sensor_msgs/msg/JointState",
             "/rabbit/hw/command": "rabbit_msgs/msg/MotorCommand", "/rabbit/contacts": "rabbit_msgs/msg/ContactState"}
    with BagWriter(path) as w:
        for t, ty in types.items():
            w.add_topic(t, ty)
        for i, (topic, msg) in enumerate(pairs):
            w.write(topic, serialize_message(msg), i, i)
    return BagReader(path)


def test_identical_streams_pass(tmp_path):
    pairs = _outputs(30)
    recorded = recorded_outputs(_bag(tmp_path / "r.mcap", pairs))
    assert sum(len(v) for v in recorded.values()) == 90
    assert compare(recorded, produced_stream(_outputs(30))) is None


def test_one_altered_command_is_named_by_topic_cycle_and_field(tmp_path):
    recorded = recorded_outputs(_bag(tmp_path / "r.mcap", _outputs(30)))
    produced = _outputs(30)
    cmd = produced[3 * 17 + 1][1]
    cmd.effort[2] = math.nextafter(cmd.effort[2], 10.0)  # one ulp
    d = compare(recorded, produced_stream(produced))
    assert (d.topic, d.cycle, d.field) == ("/rabbit/hw/command", 17, "effort[2]")
    assert d.recorded == 1.7000000000000002 and d.produced == math.nextafter(1.7000000000000002, 10.0)
    assert "effort[2]" in str(d) and "cycle 17" in str(d)


def test_header_stamps_are_compared(tmp_path):
    recorded = recorded_outputs(_bag(tmp_path / "r.mcap", _outputs(10)))
    produced = _outputs(10)
    produced[3 * 4 + 1][1].header.stamp.nanosec += 1
    d = compare(recorded, produced_stream(produced))  # the command is keyed by its cycle field
    assert (d.topic, d.cycle, d.field) == ("/rabbit/hw/command", 4, "header.stamp.nanosec")


def test_missing_and_extra_messages_diverge():
    pairs = _outputs(5)
    rec = {"/rabbit/contacts": {cycle_of(m): m for t, m in pairs if t == "/rabbit/contacts"}}
    d = compare(rec, [(t, c, m) for t, c, m in produced_stream(pairs) if not (t == "/rabbit/contacts" and c == 3)])
    assert (d.topic, d.cycle, d.reason) == ("/rabbit/contacts", 3, "not re-produced")
    extra = produced_stream(pairs + [("/rabbit/contacts", _outputs(7)[-1][1])])
    d = compare(rec, extra)
    assert (d.cycle, d.reason) == (6, "not in the recording")
    # stopping early is fine when told how far the run went
    assert compare(rec, [x for x in produced_stream(pairs) if x[1] <= 2], through_cycle=2) is None


def test_floats_compare_by_their_bits():
    from rabbit_msgs.msg import MotorCommand
    a, b = MotorCommand(), MotorCommand()
    b.effort[1] = -0.0
    assert first_difference(a, b) == ("effort[1]", 0.0, -0.0)
    a.effort[0] = b.effort[0] = float("nan")
    b.effort[1] = 0.0
    assert first_difference(a, b) is None


def test_cdr_bytes_are_decoded_when_they_differ(tmp_path):
    reader = _bag(tmp_path / "r.mcap", _outputs(3))
    raw = {m.topic: m.data for m in reader.messages(["/rabbit/hw/command"])}
    rec = {"/rabbit/hw/command": {2: raw["/rabbit/hw/command"]}}
    same = _outputs(3)[3 * 2 + 1][1]

    def decode(topic, data):
        return reader.decoder(topic)(data)
    v = Verifier(rec, decode=decode)
    assert v.feed("/rabbit/hw/command", 2, serialize_message(same)) is None  # padding may differ, fields do not
    same.mode = 1
    v = Verifier(rec, decode=decode)
    assert v.feed("/rabbit/hw/command", 2, serialize_message(same)).field == "mode"
