"""rabbit_runtime.lean: records out as the bytes rclpy would send, refused buffers reported with topic
and cycle, in-process records first and observer bytes only when matched, the sample-driven clock."""
from __future__ import annotations

import pytest

from rabbit_runtime.bus import LocalBus
from rabbit_runtime.codec import codec_for
from rabbit_runtime.lean import RecordPublisher, as_record, cycle_hint, decoding


class _Pub:
    def __init__(self, subscribers=1):
        self.sent, self.subscribers = [], subscribers

    def publish(self, data):
        self.sent.append(data)

    def get_subscription_count(self):
        return self.subscribers


class _Diag:
    def __init__(self):
        self.errors = []

    def error(self, key, message):
        self.errors.append((key, message))


def _command(cycle=42):
    c = codec_for("rabbit_msgs/msg/MotorCommand")
    return c, c.Record(0, 63000000, "", cycle, (1.0, -2.5, float("nan"), 0.0), 2)


def test_record_publisher_sends_the_codec_bytes_and_converts_message_objects():
    from rabbit_msgs.msg import MotorCommand
    from rclpy.serialization import deserialize_message
    c, rec = _command()
    pub = _Pub()
    rp = RecordPublisher(pub, c)
    rp.publish(rec)
    assert pub.sent == [c.encode(*rec)]
    m = deserialize_message(pub.sent[0], MotorCommand)
    assert m.cycle == 42 and list(m.effort[:2]) == [1.0, -2.5] and m.mode == 2
    rp.publish(c.to_message(rec, MotorCommand))          # a message object: the same bytes
    assert pub.sent[1] == pub.sent[0]
    assert rp.get_subscription_count() == 1
    assert repr(as_record(c, m)) == repr(c.decode(pub.sent[0]))   # repr: NaN compares equal to itself


def test_a_refused_buffer_is_reported_with_topic_and_cycle_and_dropped():
    c, rec = _command(cycle=1234)
    diag, got = _Diag(), []
    cb = decoding(c, "/rabbit/hw/command", got.append, diag)
    data = c.encode(*rec)
    cb(data)
    assert got and got[0].cycle == 1234
    cb(data[:-9])                     # truncated
    assert len(got) == 1
    (key, msg), = diag.errors
    assert key == "rejected:/rabbit/hw/command"
    assert "/rabbit/hw/command" in msg and "cycle 1234" in msg and "MotorCommand" in msg and "dropped" in msg
    assert cycle_hint(c, b"\x00\x01") is None


def test_on_a_local_bus_records_go_in_process_first_and_bytes_only_to_matched_observers():
    c, rec = _command()
    bus = LocalBus(["/t"])
    seen, watched, quiet = [], _Pub(1), _Pub(0)
    bus.subscribe("/t", seen.append)
    bus.publisher("/t", RecordPublisher(watched, c)).publish(rec)
    assert seen == [rec] and watched.sent == [c.encode(*rec)]
    bus2 = LocalBus(["/t"])
    bus2.subscribe("/t", seen.append)
    bus2.publisher("/t", RecordPublisher(quiet, c)).publish(rec)
    assert len(seen) == 2 and quiet.sent == []
    # what each publisher counts is what reached the middleware: the recording's reference
    rp_watched, rp_quiet = RecordPublisher(_Pub(1), c), RecordPublisher(_Pub(0), c)
    bus3 = LocalBus(["/a", "/b"])
    bus3.subscribe("/a", seen.append)
    for _ in range(3):
        bus3.publisher("/a", rp_watched).publish(rec)
        bus3.publisher("/b", rp_quiet).publish(rec)
    rp_watched.publish_bytes(c.encode(*rec))
    assert rp_watched.published == 4 and rp_quiet.published == 0


def test_sample_clock_drives_the_node_clock_on_sim_time():
    import rclpy
    from rclpy.parameter import Parameter
    from rabbit_runtime.lean import follow_samples
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        a = rclpy.create_node("lean_a", context=ctx, parameter_overrides=[Parameter("use_sim_time", value=True)])
        b = rclpy.create_node("lean_b", context=ctx, parameter_overrides=[Parameter("use_sim_time", value=True)])
        sc = follow_samples([a, b], 1_500_000)
        assert sc is not None and sc.listening()          # until the graph runs: one /clock reader
        sc.advance(0, 7_500_000)
        assert a.get_clock().now().nanoseconds == b.get_clock().now().nanoseconds == 7_500_000
        sc.advance(0, 3_000_000)                          # never backwards
        assert a.get_clock().now().nanoseconds == 7_500_000
        assert a.get_clock().ros_time_is_active
        wall = rclpy.create_node("lean_wall", context=ctx)
        assert follow_samples([wall], 1_500_000) is None  # not on sim time: untouched
        for n in (a, b, wall):
            n.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


if __name__ == "__main__":
    raise SystemExit(pytest.main([__file__, "-q"]))
