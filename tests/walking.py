"""Shared helpers of the graph-level walking tests."""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Dict, List

from rabbit_control.graph.bringup import WalkOptions, run_walk
from rabbit_control.graph.scenario import Scenario
from rabbit_control.recording.reader import BagReader


def walk(tmp: Path, name: str, **kw) -> dict:
    """Run `rabbit walk` in-process (the same code path as the command) with a log dir under ``tmp``.
    Scenario fields (start, gait_schedule, push_force_n, ...) may be given directly."""
    kw.setdefault("timeout_s", 1800.0)  # lockstep runs at the machine's pace; a loaded CI machine is slow
    scenario_fields = {f.name for f in dataclasses.fields(Scenario)}
    sc = {k: kw.pop(k) for k in list(kw) if k in scenario_fields}
    if "gait_schedule" in sc:
        sc["gait_schedule"] = tuple(tuple(x) for x in sc["gait_schedule"])
    opt = WalkOptions(log_dir=str(tmp / f"logs-{name}"), quiet=True, scenario=Scenario(**sc), **kw)
    return run_walk(opt)


def commands(bag: Path) -> List[tuple]:
    """(cycle, effort tuple, mode, stamp ns) of the recorded MotorCommand of each cycle, in order.

    On a loaded machine the bridge re-publishes a waiting sample and the controller re-sends
    its answer: such a re-sent command must equal the first one of its cycle (checked here),
    and is counted once.
    """
    from rclpy.serialization import deserialize_message
    from rabbit_msgs.msg import MotorCommand
    first: Dict[int, tuple] = {}
    for m in BagReader(bag).messages(["/rabbit/hw/command"]):
        c = deserialize_message(m.data, MotorCommand)
        row = (int(c.cycle), tuple(float(x) for x in c.effort), int(c.mode),
               c.header.stamp.sec * 10**9 + c.header.stamp.nanosec)
        assert first.setdefault(row[0], row) == row, f"cycle {row[0]}: a re-sent command differs from the first"
    return [first[k] for k in sorted(first)]


def cycles_of(bag: Path, topic: str, msg_type) -> List[int]:
    """The distinct cycles recorded on ``topic``, in order (re-publications of a sample counted once)."""
    from rclpy.serialization import deserialize_message
    return sorted({int(deserialize_message(m.data, msg_type).cycle) for m in BagReader(bag).messages([topic])})


def speed_between(summary: Dict, first: int, last: int, period_s: float = 0.0015) -> float:
    """Mean hip speed from impact ``first`` to impact ``last`` (1-based step numbers) [m/s]."""
    x, c = summary["impact_hip_x_m"], summary["impact_cycles"]
    return (x[last - 1] - x[first - 1]) / ((c[last - 1] - c[first - 1]) * period_s)


def recorded_walk(bag: Path) -> Dict:
    """What `rabbit report` says of the walk in ``bag`` (report.truth.walk_summary: the monitor's own
    definitions applied to the recorded phases and truth): steps, speed, cycles_recorded, ..."""
    from rabbit_control.report.data import load_run
    from rabbit_control.report.truth import walk_summary
    from rabbit_description.model import RabbitModel
    from rabbit_description.parameters import load_parameters
    return walk_summary(load_run(BagReader(bag)), RabbitModel(load_parameters()))


def offline_commands(gait_name: str, n_cycles: int) -> List[tuple]:
    """The offline loop's commands (rabbit_control.graph.offline.OfflineRun, the orbit start, the library gait
    ``gait_name``) over ``n_cycles`` cycles at most (a recording's length decides), each a tuple of floats."""
    from rabbit_control.graph.offline import OfflineRun
    from rabbit_control.hzd.gait import library_gait_path, load_gait
    from rabbit_description.parameters import load_parameters
    p = load_parameters()
    run = OfflineRun(load_gait(library_gait_path(gait_name), expected_fingerprint=p.fingerprint()), p,
                     scenario=Scenario(start="orbit"))
    run.run(steps=100, max_time_s=n_cycles * 0.0015)
    return [tuple(float(x) for x in e) for e in run.commands]


def spawn_walk(tmp: Path, name: str, args) -> tuple:
    """`rabbit walk ... --record tmp/NAME.mcap --summary tmp/NAME.json --log-dir tmp/logs-NAME -q` started as
    its own process (``args`` before those), its output to tmp/NAME.out: (the Popen, the open output file)."""
    import os
    import subprocess
    import sys
    argv = [sys.executable, "-m", "rabbit_control.cli", "walk", *args, "--record", str(tmp / f"{name}.mcap"),
            "--summary", str(tmp / f"{name}.json"), "--log-dir", str(tmp / f"logs-{name}"), "-q"]
    out = open(tmp / f"{name}.out", "w")
    return subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, env=dict(os.environ)), out
