"""How many of a real-time walk's first cycles miss their deadline, over several short walks.

    python tools/startup_misses.py [--walks 3] [--seconds 4] [--container processes|composed]
                                   [--first 50] [-- EXTRA rabbit walk ARGS ...]

Runs `rabbit walk --mode realtime --start orbit --duration SECONDS --container C` WALKS times (with
any EXTRA arguments after ``--``, e.g. ``-- --rt-priority 0`` or ``-- --set sim_bridge.X=Y``) and prints
per walk the cycles below FIRST whose command missed its tick (the bridge's final counters,
``realtime_missed_cycles``), all the walk's misses, the start-up's re-publications of sample 0 and the
loop's own stalls (``realtime_skips``). Run two variants alternately, one call each, to compare them:
the VM moves every figure from minute to minute. Run from the project root after `. ./env.sh`.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path


def main() -> int:
    argv = sys.argv[1:]
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--walks", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--container", default="processes", choices=("processes", "composed"))
    ap.add_argument("--first", type=int, default=50)
    a = ap.parse_args(argv[:argv.index("--")] if "--" in argv else argv)
    early_all = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "s.json"
        for w in range(a.walks):
            cmd = ["rabbit", "walk", "--mode", "realtime", "--start", "orbit", "--duration", str(a.seconds),
                   "--container", a.container, "-q", "--summary", str(out), *extra]
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            s = json.loads(out.read_text())
            b = s["bridge_final"]
            missed = b.get("realtime_missed_cycles", [])
            early = [c for c in missed if c < a.first]
            early_all.append(len(early))
            print(f"walk {w + 1}: {len(early)} of cycles 1-{a.first - 1} missed {early[:25]}; all misses {len(missed)}; "
                  f"sample 0 re-published {b.get('sensor_republishes')}; loop stalls {b.get('realtime_skips', [])[:4]}; "
                  f"fell {s['fell']}", flush=True)
    print(f"cycles 1-{a.first - 1} missed per walk: {early_all} ({' '.join(extra) or 'defaults'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
