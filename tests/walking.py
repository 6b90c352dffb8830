"""Shared helpers of the graph-level walking tests."""
from __future__ import annotations

from pathlib import Path
from typing import Dict, List

from rabbit_control.graph.bringup import WalkOptions, run_walk
from rabbit_control.recording.reader import BagReader


def walk(tmp: Path, name: str, **kw) -> dict:
    """Run `rabbit walk` in-process (the same code path as the command) with a log dir under ``tmp``."""
    opt = WalkOptions(log_dir=str(tmp / f"logs-{name}"), quiet=True, **kw)
    return run_walk(opt)


def commands(bag: Path) -> List[tuple]:
    """(cycle, effort tuple, mode, stamp ns) of every recorded MotorCommand, in order."""
    from rclpy.serialization import deserialize_message
    from rabbit_msgs.msg import MotorCommand
    out = []
    for m in BagReader(bag).messages(["/rabbit/hw/command"]):
        c = deserialize_message(m.data, MotorCommand)
        out.append((int(c.cycle), tuple(float(x) for x in c.effort), int(c.mode),
                    c.header.stamp.sec * 10**9 + c.header.stamp.nanosec))
    return out


def cycles_of(bag: Path, topic: str, msg_type) -> List[int]:
    from rclpy.serialization import deserialize_message
    return [int(deserialize_message(m.data, msg_type).cycle) for m in BagReader(bag).messages([topic])]


def speed_between(summary: Dict, first: int, last: int, period_s: float = 0.0015) -> float:
    """Mean hip speed from impact ``first`` to impact ``last`` (1-based step numbers) [m/s]."""
    x, c = summary["impact_hip_x_m"], summary["impact_cycles"]
    return (x[last - 1] - x[first - 1]) / ((c[last - 1] - c[first - 1]) * period_s)
