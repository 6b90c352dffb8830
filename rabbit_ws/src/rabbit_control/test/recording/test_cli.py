"""`rabbit replay`: --info describes a recording; --verify reports the graph's verdict."""
import sys
import types

from rclpy.serialization import serialize_message

from rabbit_control.cli import main
from rabbit_control.recording.verify import OUTPUT_TOPICS, Divergence
from rabbit_control.recording.writer import BagWriter


def _bag(path):
    from rabbit_msgs.msg import MotorCommand
    with BagWriter(path) as w:
        w.add_topic("/rabbit/hw/command", "rabbit_msgs/msg/MotorCommand")
        for k in range(5):
            w.write("/rabbit/hw/command", serialize_message(MotorCommand(cycle=k)), k, k)
    return path


def test_info_lists_topics_types_and_counts(tmp_path, capsys):
    assert main(["replay", str(_bag(tmp_path / "a.mcap")), "--info"]) == 0
    out = capsys.readouterr().out
    assert "/rabbit/hw/command" in out and "rabbit_msgs/msg/MotorCommand" in out and " 5 msgs" in out
    assert "Profile:        ros2" in out


def test_info_on_a_truncated_file_is_a_one_line_error_unless_recovering(tmp_path, capsys):
    path = _bag(tmp_path / "a.mcap")
    path.write_bytes(path.read_bytes()[:200])
    assert main(["replay", str(path), "--info"]) == 2
    assert "truncated" in capsys.readouterr().err
    assert main(["replay", str(path), "--info", "--recover"]) == 0
    assert "DAMAGED" in capsys.readouterr().out


def test_verify_exit_status_follows_the_graphs_verdict(tmp_path, capsys, monkeypatch):
    path = _bag(tmp_path / "a.mcap")
    verdict = {"d": None}
    calls = []
    fake = types.ModuleType("rabbit_control.graph.replay")

    def run_verify(p, *, recover, topics, quiet):
        calls.append((p, recover, topics, quiet))
        return verdict["d"]
    fake.run_verify = run_verify
    monkeypatch.setitem(sys.modules, "rabbit_control.graph.replay", fake)
    assert main(["replay", str(path), "--verify", "--topics", "/rabbit/hw/command"]) == 0
    assert main(["replay", str(path), "--verify", "-q"]) == 0     # -q: no progress, no notes
    assert calls == [(path, False, ("/rabbit/hw/command",), False), (path, False, OUTPUT_TOPICS, True)]
    verdict["d"] = Divergence("/rabbit/hw/command", 3, "effort[1]", 1.0, 2.0, "value differs")
    assert main(["replay", str(path), "--verify"]) == 1
    assert "cycle 3, field effort[1]" in capsys.readouterr().out
