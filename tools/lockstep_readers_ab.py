"""A/B of the lockstep readers' QoS: best effort (the default on one host) against reliable.

Runs `rabbit walk --mode lockstep --start orbit --steps N` alternately with every node's
``lockstep_readers`` at its default (auto: best effort with the project's one-host profile) and
at ``reliable`` (the QoS before; the walk monitor follows the bridge's value), for each
arrangement, and prints per run the throughput [cycles/s] and the CPU of each process per cycle
[us] (the walk summary's ``cpu_us_per_cycle``), with the steps and speed (equal in both: the same
walk). Then the medians per arrangement and variant, and their ratio. Timing figures: read them
against each other within one run (the VM moves 2x from minute to minute).

    python tools/lockstep_readers_ab.py [--rounds 3] [--steps 40] [--containers processes,composed]

Run from the project root after `. ./env.sh`.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from rabbit_control.nodes.specs import CONTROL_NODES

NODES = ("sim_bridge", *CONTROL_NODES)


def walk(container: str, steps: int, reliable: bool, out: Path) -> dict:
    cmd = ["rabbit", "walk", "--mode", "lockstep", "--container", container, "--start", "orbit",
           "--steps", str(steps), "-q", "--summary", str(out)]
    if reliable:
        for n in NODES:
            cmd += ["--set", f"{n}.lockstep_readers=reliable"]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return json.loads(out.read_text())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--containers", default="processes,composed")
    a = ap.parse_args()
    rows: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(a.rounds):
            for container in a.containers.split(","):
                for variant in ("reliable", "best_effort"):
                    s = walk(container, a.steps, variant == "reliable", Path(tmp) / "s.json")
                    rate = s["cpu_window_cycles"] / s["cpu_window_s"]
                    cpu = {k.split()[0]: v for k, v in s["cpu_us_per_cycle"].items()}
                    rows.setdefault((container, variant), []).append((rate, cpu))
                    print(f"round {r + 1} {container:9s} {variant:11s} {rate:6.0f} cycles/s  steps {s['steps']} "
                          f"speed {s['mean_speed_mps']:.6f} m/s  CPU/cycle [us] "
                          + " ".join(f"{k} {v:.0f}" for k, v in cpu.items()), flush=True)
    print("\nmedians (best effort / reliable):")
    for container in a.containers.split(","):
        rel, be = rows[(container, "reliable")], rows[(container, "best_effort")]
        r_rel, r_be = statistics.median(x[0] for x in rel), statistics.median(x[0] for x in be)
        line = [f"{container}: {r_be:.0f} / {r_rel:.0f} cycles/s ({r_be / r_rel:.2f}x)"]
        for k in rel[0][1]:
            c_rel, c_be = statistics.median(x[1][k] for x in rel), statistics.median(x[1][k] for x in be)
            line.append(f"{k} {c_be:.0f} / {c_rel:.0f} us ({c_be / c_rel:.2f}x)")
        print("  " + "; ".join(line))
    return 0


if __name__ == "__main__":
    sys.exit(main())
