"""Where the time of a control cycle goes, hop by hop, from the graph's own timestamps.

    python tools/rt_trace.py --walk [--seconds 20] [--container processes|composed] [--mode realtime|lockstep]
                             [--set N.P=V ...] [--first N] DIR
    python tools/rt_trace.py DIR                  # a directory traced before

``--walk`` runs `rabbit walk --mode realtime --start orbit --duration SECONDS` (the bench's SCHED_FIFO
priorities, bridge 80 and nodes 70) with RABBIT_TRACE_DIR=DIR (rabbit_runtime.trace): every process
writes one event per control-path message it takes or publishes. Then, per sensor cycle, the path
sample -> driver -> joint states -> estimator -> state -> commutation -> phase -> controller ->
command -> bridge is lined up on the machine's monotonic clock, and the tool prints:

- each hop (the publish call began in one process -> the next took the message: the publish, the
  middleware, the wake-up) and each node (taken -> its output's publish began: decoding, checks,
  the core, encoding), p10/p50/p90/p99 [us]; composed, the container is one node (its topics are calls);
- the slow cycles (sample to command over ``--slow-ms``): each segment's mean excess over its median;
- the bridge's plant steps: how long, and how many ended after the next tick was due.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from rabbit_runtime.trace import GC_END, GC_START, PLANT_END, PLANT_START, PUBLISHING, TAKEN
from rt_walk_cpu import walk_command   # tools/: the same walk as the CPU measurements

PATH = ("hw/sensors", "joint_states", "state", "phase", "hw/command")   # the control path, in order
PERIOD_NS = 1_500_000


def run_walk(out: Path, seconds: float, container: str, sets: list, mode: str = "realtime") -> dict:
    out.mkdir(parents=True, exist_ok=True)
    for f in out.glob("*.json"):
        f.unlink()
    summary = out / "walk_summary.json.txt"
    cmd = walk_command(mode, container, seconds, summary, sets, steps=max(2, int(seconds / 0.51)))
    subprocess.run(cmd, env={**os.environ, "RABBIT_TRACE_DIR": str(out)}, check=True,
                   stdout=subprocess.DEVNULL)
    return json.loads(summary.read_text()) if summary.exists() else {}


def load(directory: Path) -> dict:
    """{process: ([(t_ns, topic, kind, stamp_ns), ...] of its messages and plant steps, [... of its garbage
    collections])} of every trace file in ``directory``."""
    out = {}
    for f in sorted(directory.glob("*.json")):
        if f.name.startswith("walk_summary"):
            continue
        j = json.loads(f.read_text())
        out[j["process"]] = ([tuple(e) for e in j["events"]], [tuple(e) for e in j.get("gc", [])])
    return out


def first_times(events) -> dict:
    """{(topic, kind): {stamp: first time}}."""
    out: dict = {}
    for t, topic, kind, stamp in events:
        m = out.setdefault((topic, kind), {})
        if stamp not in m:
            m[stamp] = t
    return out


def segments(procs: dict, namespace: str):
    """[(label, {stamp: start}, {stamp: end})] along the path, and the bridge's process name."""
    times = {p: first_times(ev) for p, (ev, _) in procs.items()}
    name = lambda rel: f"{namespace.rstrip('/')}/rabbit/{rel}"   # noqa: E731
    publisher = {}
    for rel in PATH:
        publisher[rel] = next((p for p, t in times.items() if (name(rel), PUBLISHING) in t), None)
    bridge = publisher["hw/sensors"]
    if bridge is None:
        raise SystemExit("no process published the sensor samples: was the walk traced (RABBIT_TRACE_DIR)?")
    segs = []
    # the hops: a path topic taken, through the middleware, by the process that carries the path on
    # (composed: the container's topics are calls, and its observer copies are not on the path)
    hops = []
    for i, rel in enumerate(PATH):
        pub = publisher[rel]
        if pub is None:
            continue
        later = [publisher[r] for r in PATH[i + 1:] if publisher[r]] + [bridge]
        consumer = next((p for p in later if p != pub and (name(rel), TAKEN) in times[p]), None)
        if consumer is not None:
            hops.append((rel, pub, consumer))
    for j, (rel, pub, consumer) in enumerate(hops):
        if j > 0 and hops[j - 1][2] == pub:
            prev = hops[j - 1][0]
            segs.append((f"{pub}: {prev} in -> {rel} out", times[pub][(name(prev), TAKEN)],
                         times[pub][(name(rel), PUBLISHING)]))
        segs.append((f"hop {rel}: {pub} -> {consumer}", times[pub][(name(rel), PUBLISHING)],
                     times[consumer][(name(rel), TAKEN)]))
    total = ("TOTAL sample out -> command in", times[bridge][(name("hw/sensors"), PUBLISHING)],
             times[bridge][(name("hw/command"), TAKEN)])
    return segs, total, bridge


def durations(a: dict, b: dict, stamps) -> np.ndarray:
    return np.array([(b[s] - a[s]) / 1e3 if s in a and s in b else np.nan for s in stamps])


def spans(events, start_kind: int, end_kind: int) -> list:
    """[(start [ns], end [ns], the start's stamp)] of each start event followed by its end."""
    out, start = [], None
    for t, _, kind, stamp in events:
        if kind == start_kind:
            start = (t, stamp)
        elif kind == end_kind and start is not None:
            out.append((start[0], t, start[1]))
            start = None
    return out


def plant_overruns(events) -> tuple:
    """(plant step durations [us], steps that ended more than a period after the sample before them)."""
    pubs = sorted(t for t, topic, kind, _ in events if kind == PUBLISHING and topic.endswith("hw/sensors"))
    steps = spans(events, PLANT_START, PLANT_END)
    late = 0
    for start, end, _ in steps:
        i = np.searchsorted(pubs, start)
        if 0 < i and end > pubs[i - 1] + PERIOD_NS:
            late += 1
    return np.array([(e - s) / 1e3 for s, e, _ in steps]), late


def gc_pauses(procs: dict) -> None:
    """Per process: Python's garbage collections while the graph ran (between its first and last message)."""
    print("\ngarbage collections while the graph ran: count by generation; p50 / p99 / max [us]")
    for name, (events, gcs) in sorted(procs.items()):
        msgs = [t for t, _, kind, _ in events if kind in (TAKEN, PUBLISHING)]
        during = [(s, e, g) for s, e, g in spans(gcs, GC_START, GC_END) if msgs and min(msgs) <= s <= max(msgs)]
        if during:
            us = [(e - s) / 1e3 for s, e, _ in during]
            gens = [g for _, _, g in during]
            p50, p99 = np.percentile(us, [50, 99])
            print(f"  {name:20s} {({g: gens.count(g) for g in sorted(set(gens))})}; {p50:.0f} / {p99:.0f} / {max(us):.0f}")


def first_cycles(labels: list, rows: list, tot: np.ndarray, stamps: list, n: int) -> None:
    """The first ``n`` cycles answered, each segment and the total [us]: the start-up, cycle by cycle."""
    short = [label.split(":")[0].replace("hop ", "")[:9] for label in labels]
    print(f"\nthe first {min(n, len(stamps))} cycles [us]: " + ", ".join(f"{s} = {label}" for s, label in
                                                                    zip(short, labels) if s != label))
    print(f"{'stamp':>6s} " + " ".join(f"{s:>9s}" for s in short) + f" {'total':>7s}")
    for i, st in enumerate(stamps[:n]):
        cells = " ".join(f"{d[i]:9.0f}" if np.isfinite(d[i]) else f"{'-':>9s}" for _, d in rows)
        print(f"{st / PERIOD_NS:6.0f} {cells} {tot[i]:7.0f}")


def report(directory: Path, namespace: str, slow_ms: float, first: int = 0) -> None:
    procs = load(directory)
    segs, total, bridge = segments(procs, namespace)
    stamps = sorted(total[2])
    rows = [(label, durations(a, b, stamps)) for label, a, b in segs]
    tot = durations(total[1], total[2], stamps)
    print(f"{len(stamps)} cycles answered; processes traced: {', '.join(sorted(procs))}")
    print(f"{'segment':52s} {'p10':>7s} {'p50':>7s} {'p90':>7s} {'p99':>7s}  [us]")
    for label, d in rows + [(total[0], tot)]:
        d = d[np.isfinite(d)]
        if len(d):
            print(f"{label:52s} " + " ".join(f"{v:7.0f}" for v in np.percentile(d, [10, 50, 90, 99])))
    m = np.array([d for _, d in rows]).T
    slow = tot > slow_ms * 1e3
    if slow.any():
        med = np.nanmedian(m, axis=0)
        print(f"\n{int(slow.sum())} cycles slower than {slow_ms} ms ({100 * slow.mean():.2f} %): mean excess over "
              f"the median per segment [us]")
        for (label, _), x in zip(rows, np.nanmean(m[slow], axis=0) - med):
            print(f"  {label:50s} {x:+8.0f}")
    if first > 0:
        first_cycles([label for label, _ in rows], rows, tot, stamps, first)
    durs, late = plant_overruns(procs[bridge][0])
    if len(durs):
        print(f"\nplant steps: {len(durs)}, p50 {np.percentile(durs, 50):.0f} us, p99 {np.percentile(durs, 99):.0f} us, "
              f"max {durs.max():.0f} us; {late} ended more than a period after the sample before them "
              f"(in real time: the bridge itself late for its next tick)")
    gc_pauses(procs)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", type=Path)
    ap.add_argument("--walk", action="store_true", help="run a traced real-time walk into DIR first")
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--container", choices=("processes", "composed"), default="processes")
    ap.add_argument("--mode", choices=("realtime", "lockstep"), default="realtime",
                    help="lockstep: the same path, each cycle as fast as the graph answers (normal scheduling)")
    ap.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE")
    ap.add_argument("--namespace", default="", help="the graph's namespace (default: none)")
    ap.add_argument("--slow-ms", type=float, default=1.4, help="cycles slower than this are broken down")
    ap.add_argument("--first", type=int, default=0, metavar="N",
                    help="also print the first N cycles answered, segment by segment (the start-up)")
    a = ap.parse_args(argv)
    if a.walk:
        s = run_walk(a.dir, a.seconds, a.container, a.set, a.mode)
        if s and a.mode == "realtime":
            print(f"walk: misses {100 * s.get('deadline_miss_ratio', float('nan')):.2f} %, latency p50/p99 "
                  f"{s.get('latency_p50_ms', float('nan')):.3f}/{s.get('latency_p99_ms', float('nan')):.3f} ms, "
                  f"{s.get('steps')} steps, fell {s.get('fell')}")
    report(a.dir, a.namespace, a.slow_ms, a.first)
    return 0


if __name__ == "__main__":
    sys.exit(main())
