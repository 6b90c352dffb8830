"""`rabbit walk` argument checks (issue 12): refused with one line and exit 2 before anything starts;
a refused --switch gives a non-zero exit unless --switch-best-effort."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest


def _walk(*args, timeout=120, cwd=None):
    return subprocess.run([sys.executable, "-m", "rabbit_control.cli", "walk", *args], capture_output=True,
                          text=True, timeout=timeout, cwd=cwd)


@pytest.mark.parametrize("args", [["--steps", "-1"], ["--steps", "0"], ["--steps", "x"], ["--duration", "-1"],
                                  ["--timeout", "-0.5"], ["--push-duration", "-1"], ["--duration", "nan"],
                                  ["--settle-steps", "-3"], ["--switch", "3:"]])
def test_bad_numbers_are_refused_with_one_line_and_exit_2(args):
    r = _walk(*args)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip() and not ln.startswith(("usage:", " "))]
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr


@pytest.mark.parametrize("opt,value,why", [("--record", "{d}/x.bag", "must end in .mcap"),
                                           ("--record", "{d}/missing/x.mcap", "does not exist"),
                                           ("--summary", "{d}/missing/s.json", "does not exist"),
                                           ("--summary", "{d}", "is a directory"),
                                           ("--log-dir", "{d}/file", "not a directory")])
def test_output_paths_are_checked_before_any_process_starts(tmp_path, opt, value, why):
    (tmp_path / "file").write_text("x")
    r = _walk(opt, value.format(d=tmp_path), "--log-dir" if opt != "--log-dir" else "--quiet",
              *([str(tmp_path / "logs")] if opt != "--log-dir" else []))
    assert r.returncode == 2 and why in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "logs").exists()   # nothing started


def test_a_refused_switch_makes_the_exit_non_zero(tmp_path, ros_domain):
    summary = tmp_path / "s.json"
    r = _walk("--steps", "2", "--start", "orbit", "--container", "composed", "--switch", "0:no_such_gait",
              "--summary", str(summary), "--log-dir", str(tmp_path / "logs"), "-q", timeout=300)
    s = json.loads(summary.read_text())
    assert s["gait_switches"] and s["gait_switches"][0]["accepted"] is False
    assert r.returncode != 0 and "--switch 0:no_such_gait refused" in r.stderr, r.stderr
    if s["steps"] >= 2 and not s["fell"]:
        print("refused switch: exit", r.returncode, "; the walk itself succeeded")
