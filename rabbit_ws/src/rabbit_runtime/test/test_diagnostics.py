"""Diagnostics.error: counted every time, logged at most once per throttle period per key."""
import rclpy
import pytest

from rabbit_runtime.diagnostics import Diagnostics


class Logger:
    def __init__(self):
        self.lines = []

    def warning(self, message, **kwargs):
        assert not kwargs, "rclpy's throttle is not used (it finds its caller before it decides)"
        self.lines.append(message)


class FakeNode:
    def __init__(self):
        self.logger = Logger()

    def get_logger(self):
        return self.logger

    def create_publisher(self, *args):
        return None


def test_each_key_is_logged_once_per_period_and_the_next_line_says_how_many_were_held():
    node = FakeNode()
    d = Diagnostics(node)
    for i in range(5):
        d.error("rejected:/a", f"a {i}", now_s=10.0 + 0.1 * i)
    d.error("rejected:/b", "b 0", now_s=10.2)          # another key: its own period
    d.error("rejected:/a", "a late", now_s=11.05)
    assert node.logger.lines == ["a 0", "b 0", "a late (4 more of rejected:/a not logged since the previous line)"]
    assert d.counters == {"rejected:/a": 6, "rejected:/b": 1}
    assert d.last_error == "a late" and d.level == 1


def test_unthrottled_lines_are_all_logged():
    node = FakeNode()
    d = Diagnostics(node)
    for i in range(3):
        d.error("sensor_faults", f"fault {i}", throttle_s=0.0, now_s=5.0)
    assert node.logger.lines == ["fault 0", "fault 1", "fault 2"]


@pytest.fixture
def ctx():
    c = rclpy.Context()
    rclpy.init(context=c)
    yield c
    rclpy.try_shutdown(context=c)


def test_a_throttled_and_an_unthrottled_error_from_one_node_do_not_raise(ctx):
    # rclpy refuses one call site with two throttle settings (ValueError "Requested logging filters
    # cannot be changed between calls"): a node that had rejected an input and then declared a sensor
    # fault died of it when Diagnostics passed throttle_duration_sec through.
    node = rclpy.create_node("diag_probe", context=ctx)
    try:
        d = Diagnostics(node)
        d.error("rejected:/x", "a rejected input")
        d.error("sensor_faults", "a sensor fault", throttle_s=0.0)
        d.error("rejected:/x", "another, held back")
        assert d.counters == {"rejected:/x": 2, "sensor_faults": 1}
    finally:
        node.destroy_node()
