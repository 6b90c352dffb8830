#!/usr/bin/env python3
"""The closed-loop Poincare table of docs/STUDIES.md ("Closed-loop Poincare map"): every library gait x (PD, PD + u*, IOL).

    . ./env.sh && python tools/closed_loop_table.py [--gaits walk_0p50 ...] [--workers 2] [--start rest]

Each cell is ``rabbit gait analyze GAIT --closed-loop --law ... [--feedforward]`` (the same function,
rabbit_control.hzd.closed_loop.closed_loop_analysis, with its defaults): the dominant |lambda| of the
fitted Jacobian +- its uncertainty, then the walk's own transient (DMD) +- its spread; a cell the analysis
flags is marked and its reasons listed under the table. Deterministic: the same figures on every run
(the workers only run cells side by side).
"""
from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor

GAITS = ("walk_0p50", "walk_0p60", "walk_0p75", "walk_0p90", "walk_1p00")
LAWS = (("pd", False, "PD"), ("pd", True, "PD + u*"), ("iol", False, "IOL"))


def _cell(job):
    gait_name, law, ff, start = job
    from rabbit_control.hzd.closed_loop import closed_loop_analysis
    from rabbit_control.hzd.gait import library_gait_path, load_gait
    gait = load_gait(library_gait_path(gait_name))
    t0 = time.time()
    res = closed_loop_analysis(gait, law, feedforward=ff, start=start)
    return job, gait.figures["delta_zero_sq"], res.to_json(), time.time() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gaits", nargs="+", default=list(GAITS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--start", choices=("rest", "orbit"), default="rest")
    args = ap.parse_args(argv)
    jobs = [(g, law, ff, args.start) for g in args.gaits for law, ff, _ in LAWS]
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        results = {}
        for job, d2, value, dt in pool.map(_cell, jobs):
            results[job] = (d2, value)
            print(f"# {job[0]} {value['law']}: {dt:.0f} s", file=sys.stderr, flush=True)
    notes = []
    print("| gait | δ²_zero | " + " | ".join(name for _, _, name in LAWS) + " |")
    print("|---|---|" + "---|" * len(LAWS))
    for g in args.gaits:
        cells = []
        for law, ff, name in LAWS:
            d2, v = results[(g, law, ff, args.start)]
            tr = v["transient"]
            transient = "n/a" if tr["ratio"] is None else f"{tr['ratio']:.3f} ± {tr['sd']:.3f}"
            cell = (f"{v['dominant_abs']:.3f} ± {v['dominant_abs_sd']:.3f} "
                    f"(transient {transient}; fit {v['jacobian_fit']['residual_rms_h']:.2f} h)")
            if not v["reliable"]:
                notes.append(f"{g} {name}: " + "; ".join(v["problems"]))
                cell += f" [{len(notes)}]"
            cells.append(cell)
        print(f"| {g} | {d2:.3f} | " + " | ".join(cells) + " |")
    if notes:
        print()
        for i, n in enumerate(notes, 1):
            print(f"[{i}] {n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
