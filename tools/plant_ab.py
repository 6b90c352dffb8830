"""The plant, A/B: the same walks bit for bit, and how long a touchdown's plant step takes.

    python tools/plant_ab.py [--steps 20] [--rounds 3]

Walks the offline loop of the cores on the plant (rabbit_control.graph.offline) -- walk_0p75 from
the orbit and walk_1p00 pushed from rest -- and prints, per walk, a hash of every plant state
(q, v after each step) and every command, and the median CPU time of this thread for the plant
steps that hold an impact and for the others [us] (CPU time: on this shared VM a loaded minute moves
wall times 2x; the thread's CPU time moves less). An A/B against another checkout: its packages first on PYTHONPATH
(as tools/rt_walk_cpu.py says); equal hashes = the change moved no bit of the simulation.
"""
from __future__ import annotations

import argparse
import hashlib
import sys
import time

import numpy as np


def walk(gait_name: str, start: str, steps: int) -> tuple:
    from rabbit_control.graph.offline import OfflineRun
    from rabbit_control.graph.scenario import Scenario
    from rabbit_control.hzd.gait import library_gait_path, load_gait
    from rabbit_description.parameters import load_parameters
    run = OfflineRun(load_gait(library_gait_path(gait_name)), load_parameters(), scenario=Scenario(start=start))
    h = hashlib.sha256()
    impact, other = [], []
    step = run.sim.step

    def timed():
        t0 = time.thread_time_ns()
        report = step()
        dt = (time.thread_time_ns() - t0) * 1e-9
        (impact if any(e.kind == "impact" for e in report.events) else other).append(dt)
        t = run.sim.truth()
        h.update(np.asarray(t.q).tobytes())
        h.update(np.asarray(t.v).tobytes())
        return report
    run.sim.step = timed
    s = run.run(steps=steps)
    for c in run.commands:
        h.update(np.asarray(c).tobytes())
    return s, len(run.commands), h.hexdigest()[:16], impact, other[10:]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--rounds", type=int, default=3, help="repeat each walk; the times are each round's medians")
    a = ap.parse_args(argv)
    for gait_name, start in (("walk_0p75", "orbit"), ("walk_1p00", "rest")):
        hashes, imp, oth = set(), [], []
        for _ in range(a.rounds):
            s, n, digest, impact, other = walk(gait_name, start, a.steps)
            hashes.add(digest)
            imp.append(1e6 * float(np.median(impact)) if impact else float("nan"))
            oth.append(1e6 * float(np.median(other)))
        times = lambda xs: " / ".join(f"{x:.0f}" for x in xs)   # noqa: E731
        print(f"{gait_name} from {start}: {s['steps']} steps, fell {s['fell']}, {n} cycles, "
              f"hash {'/'.join(sorted(hashes))}; CPU per impact step, median {times(imp)} us; other steps {times(oth)} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
