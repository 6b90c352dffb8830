"""The README's hand-run blocks ("Running the nodes"), extracted from README.md and run verbatim.

Each block marked ``<!-- readme-block: NAME -->`` is given to bash as written, from the
repository root, in an isolated ROS domain (its ``ros2 run`` lines go to the background, as
the README says); the test then watches ``/rabbit/phase`` with ``rabbit topic echo`` until the
robot has walked, and ends the block's process group with SIGTERM, as ``kill $(jobs -p)``
would: every process must end on it, cleanly (no traceback).
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

pytestmark = [pytest.mark.graph, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"<!-- readme-block: (?P<name>[\w-]+) -->\n```bash\n(?P<body>.*?)\n```", re.S)
STEPS = 4


def readme_blocks() -> dict:
    blocks = {m["name"]: m["body"] for m in BLOCK.finditer((ROOT / "README.md").read_text(encoding="utf-8"))}
    assert set(blocks) >= {"processes", "container"}, f"README.md: the hand-run blocks are missing: {sorted(blocks)}"
    return blocks


def test_the_readme_has_one_block_per_way_and_they_are_either_or():
    blocks = readme_blocks()
    runs = {name: re.findall(r"^ros2 run (\S+ \S+)", body, re.M) for name, body in blocks.items()}
    assert sorted(runs["processes"]) == sorted(["rabbit_sim_bridge sim_bridge", "rabbit_control encoder_driver",
                                                "rabbit_control estimator", "rabbit_control leg_commutation",
                                                "rabbit_control hzd_controller"]), runs
    assert sorted(runs["container"]) == ["rabbit_control control_container", "rabbit_sim_bridge sim_bridge"], runs


def _phase(env) -> dict:
    r = subprocess.run([sys.executable, "-m", "rabbit_control.cli", "topic", "echo", "/rabbit/phase", "--once",
                        "--wait", "60"], capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 0, r.stderr
    return yaml.safe_load(r.stdout.split("\n---")[0])


@pytest.mark.parametrize("name", ["processes", "container"])
def test_a_readme_block_run_verbatim_walks(name, ros_domain, tmp_path):
    body = readme_blocks()[name]
    env = dict(os.environ)
    log = tmp_path / f"{name}.log"
    with open(log, "wb") as out:
        # `wait`: the shell stays the group's leader while its background jobs run (the README's shell)
        shell = subprocess.Popen(["bash", "-c", body + "\nwait"], cwd=ROOT, env=env, stdout=out,
                                 stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, start_new_session=True)
    seen = []
    try:
        end = time.monotonic() + 300.0
        while time.monotonic() < end:
            assert shell.poll() is None, f"the block ended (exit {shell.returncode}):\n{log.read_text()[-3000:]}"
            p = _phase(env)
            seen.append((p["phase"], p["step"]))
            assert p["phase"] not in (3, 4), f"fell or stopped: {p}\n{log.read_text()[-3000:]}"
            if p["phase"] in (1, 2) and p["step"] >= STEPS:
                break
        else:
            pytest.fail(f"no {STEPS} steps within 300 s: {seen}\n{log.read_text()[-3000:]}")
        steps = [s for _, s in seen]
        assert steps == sorted(steps), seen   # the step count only goes up
    finally:
        os.killpg(shell.pid, signal.SIGTERM)
        try:
            shell.wait(timeout=20)
            ended_on_sigterm = True
        except subprocess.TimeoutExpired:
            ended_on_sigterm = False
            os.killpg(shell.pid, signal.SIGKILL)
            shell.wait(timeout=10)
    text = log.read_text(errors="replace")
    assert "rabbit walk: wrote out/hand.yaml" in text, text[-3000:]
    assert ended_on_sigterm, f"the block's processes did not end on SIGTERM within 20 s:\n{text[-3000:]}"
    assert "Traceback" not in text, text[-5000:]
