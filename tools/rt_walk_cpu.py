"""CPU and wakes per cycle of each process of one `rabbit walk`, and how it walked.

    python tools/rt_walk_cpu.py [--seconds 20] [--mode realtime|lockstep] [--container processes|composed] [--label L]
                                [--set NODE.PARAM=VALUE ...] [--record MCAP]

Runs `rabbit walk --start orbit` (real time: ``--duration SECONDS`` with the bench's SCHED_FIFO
priorities, bridge 80 and nodes 70; lockstep: 60 steps, ended after the sample), samples its child
processes over the middle SECONDS/2 of the run and prints one JSON line:

- ``cpu_us``: each process's user + system time, all threads (``/proc/PID/task/*/stat``), per cycle;
- ``wakes``: its main thread's voluntary context switches per cycle (``/proc/PID/task/PID/status``);
- cycles: the encoder driver's main-thread wakes (it wakes once per sample, processes arrangement;
  composed: the sampled wall time / 1.5 ms); real time also the walk summary's deadline misses,
  latency, steps seen and fall, and the bridge's counts of them (``commands_missing``, and the part
  it caused itself: ``realtime_ticks_skipped``, ``misses_after_late_tick``; ``realtime_ticks_late``).

An A/B against another checkout: put its packages first on PYTHONPATH (every node process inherits
it), e.g. ``git worktree add /tmp/old REV`` then
``PYTHONPATH=/tmp/old/rabbit_ws/src/rabbit_control:/tmp/old/rabbit_ws/src/rabbit_runtime:/tmp/old/rabbit_ws/src/rabbit_sim_bridge:$PYTHONPATH``,
and alternate the two run by run (docs/PERFORMANCE.md: figures move 2x from minute to minute here).
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def children(pid: int) -> dict:
    out = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            if int(Path(f"/proc/{d}/stat").read_text().rsplit(")", 1)[1].split()[1]) != pid:
                continue
            cmd = Path(f"/proc/{d}/cmdline").read_text().split("\0")
        except (OSError, IndexError, ValueError):
            continue
        name = next((c.rsplit("/", 1)[1] for c in cmd if "/lib/rabbit_" in c), None)
        if name:
            out[name] = int(d)
    return out


def snapshot(pids: dict) -> dict:
    out = {}
    tick = os.sysconf("SC_CLK_TCK")
    for name, pid in pids.items():
        cpu, wakes = 0, 0
        for t in os.listdir(f"/proc/{pid}/task"):
            f = Path(f"/proc/{pid}/task/{t}/stat").read_text().rsplit(")", 1)[1].split()
            cpu += int(f[11]) + int(f[12])
            if t == str(pid):
                status = Path(f"/proc/{pid}/task/{t}/status").read_text()
                wakes = int(re.search(r"^voluntary_ctxt_switches:\s+(\d+)", status, re.M).group(1))
        out[name] = (cpu / tick, wakes)
    return out


def walk_command(mode: str, container: str, seconds: float, summary: Path, sets=(), steps: int = 60,
                 record: str = "") -> list:
    """The `rabbit walk` of these measurements: from the orbit; real time for ``seconds`` with the bench's
    SCHED_FIFO priorities (bridge 80, nodes 70; recording, the recorder 1), lockstep for ``steps``;
    ``sets``: more --set NODE.P=V; ``record``: record every topic to this MCAP file."""
    cmd = ["rabbit", "walk", "--mode", mode, "--container", container, "--start", "orbit", "-q",
           "--summary", str(summary)]
    if record:
        cmd += ["--record", record]
    if mode == "realtime":   # rabbit walk's (and the bench's) priorities: rabbit_control.graph.bringup.priorities
        cmd += ["--duration", str(seconds), "--rt-priority", "80"]
    else:
        cmd += ["--steps", str(steps)]
    return cmd + sum((["--set", kv] for kv in sets), [])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--mode", choices=("realtime", "lockstep"), default="realtime")
    ap.add_argument("--container", choices=("processes", "composed"), default="processes")
    ap.add_argument("--label", default="run")
    ap.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE",
                    help="passed on to rabbit walk --set (repeatable), e.g. an A/B of one parameter")
    ap.add_argument("--record", default="", metavar="MCAP", help="record every topic (rabbit walk --record)")
    a = ap.parse_args(argv)
    summary = Path(tempfile.mkdtemp(prefix="rt_walk_cpu-")) / "summary.json"
    p = subprocess.Popen(walk_command(a.mode, a.container, a.seconds, summary, a.set, record=a.record),
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(6.0)
    pids = children(p.pid)
    before, t0 = snapshot(pids), time.monotonic()
    time.sleep(a.seconds / 2)
    after, dt = snapshot(pids), time.monotonic() - t0
    if a.mode == "lockstep":
        p.terminate()
    p.wait()
    if "encoder_driver" in after:
        cycles = after["encoder_driver"][1] - before["encoder_driver"][1]
    else:
        cycles = dt / 0.0015
    res = {"label": a.label, "mode": a.mode, "container": a.container, "load": round(os.getloadavg()[0], 1),
           "cycles_per_s": round(cycles / dt),
           "cpu_us": {k: round(1e6 * (after[k][0] - before[k][0]) / cycles) for k in after if k in before},
           "wakes": {k: round((after[k][1] - before[k][1]) / cycles, 2) for k in after if k in before}}
    if a.mode == "realtime" and summary.exists():
        s = json.loads(summary.read_text())
        res.update({k: s.get(k) for k in ("deadline_miss_ratio", "latency_p50_ms", "latency_p99_ms", "steps", "fell")})
        if a.record:   # what the recording lost, per topic (the summary's account against each node's count)
            res["recording_lost"] = (s.get("recording") or {}).get("lost")
        f = s.get("bridge_final") or {}   # the misses, and the part of them the bridge itself caused
        res.update({k: f.get(k) for k in ("commands_missing", "realtime_ticks_skipped", "realtime_ticks_late",
                                          "misses_after_late_tick")})
    print(json.dumps(res), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
