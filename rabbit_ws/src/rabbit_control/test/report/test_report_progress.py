"""`rabbit report` progress: the messages read (total from the bag's summary), then the figures drawn,
on stderr; off a terminal plain lines (no carriage return); -q: none; stdout as without it."""
import io
import re
import subprocess
import sys

from rabbit_control.report.build import build_report


def test_off_a_terminal_reading_and_drawing_are_plain_lines_with_totals(synthetic_bag, tmp_path):
    path, counts = synthetic_bag
    out = io.StringIO()
    rep = build_report(path, tmp_path / "r", gif=False, progress_stream=out)
    text = out.getvalue()
    assert "\r" not in text and "\x1b" not in text
    lines = text.splitlines()
    total = sum(counts.values())
    assert lines[0].startswith("report, reading: 1/") and "ETA" in lines[0]
    assert f"report, reading: {total}/{total} messages (100 %)" in text     # every message the summary counts
    m = re.match(r"report, figures: (\d+)/\1 figures \(100 %\)", lines[-1])
    assert m and int(m.group(1)) >= len(rep.written) - 2, lines    # every figure drawn (less summary.{json,txt})


def test_quiet_report_prints_no_progress(synthetic_bag, tmp_path):
    out = io.StringIO()
    build_report(synthetic_bag[0], tmp_path / "r", gif=False, quiet=True, progress_stream=out)
    assert out.getvalue() == ""


def test_the_cli_progress_goes_to_stderr_and_q_silences_it(synthetic_bag, tmp_path):
    def report(*extra):
        p = subprocess.run([sys.executable, "-m", "rabbit_control.cli", "report", str(synthetic_bag[0]), "-o",
                            str(tmp_path / "r"), "--no-gif", *extra], capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stdout + p.stderr
        return p.stdout, p.stderr
    out, err = report()
    assert "report, reading:" in err and "report, figures:" in err and "ETA" in err and "\r" not in err
    assert "report," not in out
    quiet_out, quiet_err = report("-q")
    assert quiet_out == out and "report," not in quiet_err
