"""Under a pseudo-terminal `rabbit walk` draws a bar with total and ETA; a degraded real-time run says so."""
import os
import pty
import select
import subprocess
import time
from pathlib import Path

import pytest

from rabbit_control.graph.bringup import degradation


def test_rabbit_walk_draws_a_bar_with_an_eta_on_a_terminal(tmp_path):
    rc, text = _under_a_terminal(["rabbit", "walk", "--steps", "3", "--start", "orbit",
                                  "--log-dir", str(tmp_path / "logs")])
    assert rc == 0, text[-2000:]
    assert "\r\x1b[Kwalk: [" in text and "/3 steps" in text and "ETA" in text, text[-2000:]


def test_a_run_missing_more_deadlines_than_the_threshold_is_flagged_degraded():
    ok = degradation({"deadline_miss_ratio": 0.004}, 0.01)
    assert ok == {"degraded": False}
    bad = degradation({"deadline_miss_ratio": 0.66}, 0.01)
    assert bad["degraded"] and "66.0% of the deadlines missed" in bad["degraded_reason"]
    assert "tracking_rms_rad" in bad["degraded_figures"]


def _under_a_terminal(argv, timeout_s=300):
    """Run argv with stdout and stderr on a pseudo-terminal: (exit status, everything it wrote)."""
    master, slave = pty.openpty()
    proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=slave, stderr=slave, close_fds=True)
    os.close(slave)
    out = b""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        r, _, _ = select.select([master], [], [], 1.0)
        if r:
            try:
                chunk = os.read(master, 4096)
            except OSError:
                break
            if not chunk:
                break
            out += chunk
        elif proc.poll() is not None:
            break
    proc.wait(timeout=60)
    os.close(master)
    return proc.returncode, out.decode(errors="replace")


# Any recording serves rabbit report; the verify bar needs the one of this machine's numeric platform
# (tests/numeric_platform.py: a recording from another platform diverges in the last bits).
FIXTURE = sorted((Path(__file__).parent / "fixtures").glob("walk_2steps_pre_runtime.*.mcap"))[0]


def test_rabbit_report_draws_bars_for_reading_and_drawing_on_a_terminal(tmp_path):
    rc, text = _under_a_terminal(["rabbit", "report", str(FIXTURE), "-o", str(tmp_path / "r"), "--no-gif"])
    assert rc == 0, text[-2000:]
    assert "\r\x1b[Kreport, reading: [" in text and "messages" in text, text[-2000:]
    assert "\r\x1b[Kreport, figures: [" in text and "ETA" in text, text[-2000:]
    assert "wrote " in text


@pytest.mark.graph
@pytest.mark.slow
def test_rabbit_replay_verify_draws_a_bar_of_the_bags_cycles_on_a_terminal(tmp_path):
    from numeric_platform import pre_runtime_fixture
    from rabbit_control.recording.reader import BagReader
    fixture = pre_runtime_fixture()
    samples = BagReader(fixture).topics["/rabbit/hw/sensors"].message_count
    rc, text = _under_a_terminal(["rabbit", "replay", str(fixture), "--verify"], timeout_s=600)
    assert rc == 0, text[-2000:]
    assert "\r\x1b[Kverify: [" in text and f"/{samples} cycles" in text and "ETA" in text, text[-2000:]
    assert "every output message re-produced identically" in text


def test_quiet_prints_no_progress_on_a_terminal(tmp_path):
    rc, text = _under_a_terminal(["rabbit", "report", str(FIXTURE), "-o", str(tmp_path / "r"), "--no-gif", "-q"])
    assert rc == 0, text[-2000:]
    assert "\r" not in text.replace("\r\n", "\n") and "ETA" not in text, text[-2000:]
