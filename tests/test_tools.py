"""`rabbit topic|node|param|cmd` against a graph started by hand (README, "Running the nodes").

The bridge and the four control nodes are started through their `ros2 run` executables in
an isolated ROS domain, the bridge with the gait's post-impact posture at rest and
``wait_for_start`` false, the nodes on sim time. The test then does what a newcomer would:
list the graph, read a parameter, start walking and push with `rabbit cmd`, and watch the
phase leave STANDING and the steps count up with `rabbit topic echo`.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest
import yaml

from rabbit_control.graph.processes import ProcessGroup
from rabbit_runtime import topics

pytestmark = [pytest.mark.graph, pytest.mark.slow]

NODES = ("encoder_driver", "estimator", "leg_commutation", "hzd_controller")


def rabbit(*argv: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rabbit_control.cli", *argv], capture_output=True, text=True,
                          timeout=timeout, env=dict(os.environ))


def ok(*argv: str, **kw) -> str:
    r = rabbit(*argv, **kw)
    assert r.returncode == 0, f"rabbit {' '.join(argv)}: exit {r.returncode}\n{r.stdout}\n{r.stderr}"
    return r.stdout


def one_line_error(*argv: str) -> str:
    r = rabbit(*argv)
    assert r.returncode != 0, f"rabbit {' '.join(argv)} should fail: {r.stdout}"
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rabbit: error: "), r.stderr
    return lines[0]


@pytest.fixture
def hand_started_graph(ros_domain, tmp_path):
    # README, "Looking at the graph and driving it": the walk's params file without its scheduled start and push
    params = tmp_path / "drive.yaml"
    ok("walk", "--write-params", str(params), "--set", "leg_commutation.start_walking_at_s=null",
       "--set", "sim_bridge.push_at_s=null")
    text = params.read_text()
    assert "start_walking_at_s" not in text and "push_at_s" not in text and "initial_q" in text, text
    with ProcessGroup(tmp_path / "logs", env=dict(os.environ)) as group:
        group.start("sim_bridge", "rabbit_sim_bridge", "sim_bridge", ["--ros-args", "--params-file", str(params)])
        for n in NODES:
            group.start(n, "rabbit_control", n, ["--ros-args", "--params-file", str(params)])
        # A node is discovered before its endpoints are: wait for both, as a user would before driving it.
        end = time.monotonic() + 60
        while True:
            group.check_alive()
            names = ok("node", "list").split()
            listed = ok("topic", "list").split()
            if all(f"/{n}" in names for n in ("sim_bridge", *NODES)) and all(t in listed for t in topics.absolute.CONTROL_PATH):
                break
            assert time.monotonic() < end, (f"graph not discovered: nodes {names}, missing topics "
                                            f"{[t for t in topics.absolute.CONTROL_PATH if t not in listed]}")
        yield group
        group.check_alive()


def phase(timeout: float = 30.0) -> dict:
    return yaml.safe_load(ok("topic", "echo", "/rabbit/phase", "--once", "--wait", str(timeout)).split("\n---")[0])


def test_a_newcomer_drives_and_watches_a_hand_started_graph(hand_started_graph):
    listing = ok("topic", "list")
    assert "/rabbit/phase [rabbit_msgs/msg/GaitPhase]" in listing.splitlines()
    assert "/rabbit/hw/sensors [rabbit_msgs/msg/RawSensors]" in listing.splitlines()

    law = ok("param", "get", "hzd_controller", "law")
    assert law.splitlines()[0] == "law: string pd", law
    assert "one of: pd, iol" in law, law   # the choices, from the declaration
    assert "[rad]" in ok("param", "get", "hzd_controller", "torso_offset_rad")  # the unit is in the description
    assert "torso_offset_rad" in ok("param", "list", "hzd_controller").split()

    first = phase()
    assert first["phase"] == 0 and first["step"] == 0, first          # STANDING, waiting for "start"
    assert ok("topic", "echo", "/rabbit/phase", "--once", "--field", "phase").startswith("0\n")

    # the push start rabbit walk does, in one command: a lockstep graph walks on between two commands
    # (each a fresh participant, seconds of discovery), and enabled without its push the robot tips back
    assert "with a push of 115 N for 0.25 s" in ok("cmd", "start", "--push", "115", "0.25")
    seen = []
    end = time.monotonic() + 240.0
    while time.monotonic() < end:
        p = phase()
        seen.append((p["phase"], p["step"]))
        if p["phase"] in (1, 2) and p["step"] >= 3:
            break
        assert p["phase"] not in (3, 4), f"fell or stopped: {p}"
    else:
        pytest.fail(f"no three steps within 240 s: {seen}")
    steps = [s for _, s in seen]
    assert steps == sorted(steps) and steps[-1] >= 3

    assert ok("param", "set", "hzd_controller", "torso_offset_rad", "0.05").startswith("Set parameter")
    assert ok("param", "get", "hzd_controller", "torso_offset_rad").splitlines()[0] == "torso_offset_rad: double 0.05"
    later = phase()
    assert later["phase"] in (1, 2) and later["step"] >= steps[-1], later  # still walking after the lean

    assert "push 20 N forward" in ok("cmd", "push", "20", "0.05")   # a nudge while walking
    hz = ok("topic", "hz", "/rabbit/hw/sensors", "--duration", "3")
    assert "average rate:" in hz

    # errors: one line, non-zero
    assert "no node /no_such_node" in one_line_error("param", "get", "no_such_node", "law", "--timeout", "2")
    assert "no parameter 'no_such_param'" in one_line_error("param", "get", "hzd_controller", "no_such_param")
    assert "no publisher of topic /rabbit/none" in one_line_error("topic", "echo", "/rabbit/none", "--timeout", "2")
    assert "is not a double" in one_line_error("param", "set", "hzd_controller", "torso_offset_rad", "lean")
    r = rabbit("param", "set", "hzd_controller", "torso_offset_rad", "5.0")   # out of its range: refused
    assert r.returncode == 1 and "refused" in r.stderr, (r.stdout, r.stderr)
    r = rabbit("cmd", "gait", "no_such_gait")
    assert r.returncode == 1 and "refused" in r.stderr, (r.stdout, r.stderr)
    assert "accepted" in ok("cmd", "gait", "walk_0p75")
