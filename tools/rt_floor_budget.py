"""The CPU budget of one process per node: the real-time floor given the graph's CPU, against the walk.

    python tools/rt_floor_budget.py [--seconds 20] [--rounds 2] [--fractions 0.25,0.5,0.75,1]
                                    [--miss-work-us 150] [--no-observer]
                                    [--container processes|composed]

Each round, in one stretch of minutes:

1. the real-time floor of the arrangement's shape (rabbit_control.graph.floor.realtime_floor, the
   bench's priorities and environment: 5 processes for ``processes``, 2 for ``composed``), computing
   nothing: each process's own CPU per tick;
2. the real graph, ``tools/rt_walk_cpu.py --seconds SECONDS`` (``rabbit walk --mode realtime --start orbit``):
   each process's CPU, per tick of 1.5 ms as the floor counts it (rt_walk_cpu.py's per cycle of the
   driver's wakes x its cycles per second x 1.5 ms), its misses and latency;
3. the floor again for each fraction f of the graph's extra CPU: every relay (and the head) burns
   f x (the graph process's CPU - the floor process's) per cycle. On the path, before its answer, a
   relay burns at most what its node spends between taking its input and publishing its output
   beyond a relay (ON_PATH_US); the rest after its answer. The head burns its share on every first
   answer to a tick, as the bridge integrates its plant when the command comes;
4. with ``--miss-work-us W`` (default 150, about a plant step's p50), the floor at f = 1 once more, its
   head also burning W at every tick whose answer did not come, before it publishes: the bridge steps
   its plant with the held command there, so the sample after a miss goes out a plant step late;
5. the floor at f = 1 with an observer: a process on normal scheduling reading the ring as the walk
   monitor reads the graph (realtime_floor's ``observer``; --no-observer: no such run);
6. processes: the floor at f = 1 with the graph's second inputs and outputs (realtime_floor's
   ``graph_inputs``: each node's second input, the driver's contacts, the controller's status;
   --no-graph-inputs: no such run).

The rounds alternate the order of the floors. Prints one JSON line per measurement, then a table:
CPU per cycle in all, misses and latency, per fraction and for the walk. If the floor with the
graph's CPU (f = 1) misses as the walk does, the CPU per process is what limits the walk here; the
largest f whose misses stay under 1 % is the CPU budget the issue's processes goal needs on this
machine (docs/PERFORMANCE.md, "The CPU budget of one process per node").
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

# What each node spends on the path beyond a relay that forwards raw bytes [us]: its p50 from taking its
# input to publishing its output, minus a relay's ~25 us (docs/PERFORMANCE.md, the 22 Dec trace table:
# `python tools/rt_trace.py --walk --seconds 20 out/trace_p`, driver 69, estimator 114, commutation 52,
# controller after the phase 35 us). Composed: the container's four in a row.
ON_PATH_US = {"encoder_driver": 45.0, "estimator": 90.0, "leg_commutation": 30.0, "hzd_controller": 10.0}
COMPOSED_ON_PATH_US = sum(ON_PATH_US.values())
HEAD = "bridge (head)"
PERIOD_S = 0.0015


def floor(container: str, seconds: float, log_dir: Path, extra: dict | None, fraction: float,
          miss_work_us: float = 0.0, observer: bool = False, graph_inputs: bool = False) -> dict:
    from rabbit_control.graph.bench import REALTIME_FLOOR_PROCESSES
    from rabbit_control.graph.bringup import priorities
    from rabbit_control.graph.bringup import bridge_command_poll
    from rabbit_runtime.network import local_graph_environment
    from rabbit_control.graph.floor import RELAYS, realtime_floor
    shape = REALTIME_FLOOR_PROCESSES[container]
    work, head = {}, 0.0
    if extra and fraction > 0:
        if container == "processes":
            for name in RELAYS:
                burn = max(0.0, fraction * extra.get(name, 0.0))
                on = min(burn, ON_PATH_US[name])
                work[name] = (on, burn - on)
        else:
            burn = max(0.0, fraction * extra.get("control_container", 0.0))
            on = min(burn, COMPOSED_ON_PATH_US)
            work[RELAYS[0]] = (on, burn - on)
        head = max(0.0, fraction * extra.get("sim_bridge", 0.0))
    poll = bridge_command_poll(container, "realtime")
    r = realtime_floor(shape, seconds, log_dir, priorities=priorities(80), environment=local_graph_environment,
                       command_poll_from_s=poll[0], command_poll_s=poll[1], relay_work_us=work, head_work_us=head,
                       miss_work_us=miss_work_us, observer=observer, graph_inputs=graph_inputs)
    return r


def walk(container: str, seconds: float) -> dict:
    out = subprocess.run([sys.executable, str(Path(__file__).with_name("rt_walk_cpu.py")), "--seconds", str(seconds),
                          "--container", container], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def as_graph_names(cpu: dict, container: str) -> dict:
    """The floor's CPU per process under the names of the graph's processes it stands for."""
    out = {"sim_bridge": cpu.get(HEAD, 0.0)}
    if container == "processes":
        out.update({k: v for k, v in cpu.items() if k != HEAD})
    else:
        out["control_container"] = sum(v for k, v in cpu.items() if k != HEAD)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--fractions", default="0.25,0.5,0.75,1")
    ap.add_argument("--container", choices=("processes", "composed"), default="processes")
    ap.add_argument("--miss-work-us", type=float, default=150.0, help="0: no such run")
    ap.add_argument("--no-observer", action="store_true", help="no run with an observer")
    ap.add_argument("--no-graph-inputs", action="store_true", help="no run with the graph's second inputs")
    a = ap.parse_args(argv)
    fractions = [float(x) for x in a.fractions.split(",")]
    rows = []
    with tempfile.TemporaryDirectory(prefix="rt_budget_") as tmp:
        for rnd in range(a.rounds):
            base = floor(a.container, a.seconds, Path(tmp) / f"f0-{rnd}", None, 0.0)
            base_cpu = as_graph_names(base["cpu_us_per_cycle"], a.container)
            rows.append(("floor", 0.0, rnd, base_cpu, base))
            w = walk(a.container, a.seconds)
            per_tick = w["cycles_per_s"] * PERIOD_S   # rt_walk_cpu's cycles -> ticks
            w_cpu = {k: v * per_tick for k, v in w["cpu_us"].items()}
            rows.append(("walk", None, rnd, w_cpu, w))
            extra = {k: max(0.0, v - base_cpu.get(k, 0.0)) for k, v in w_cpu.items()}
            print(json.dumps({"round": rnd, "floor_cpu_us": base_cpu, "walk": w, "extra_us": extra}), flush=True)
            runs = [(f, 0.0, False, False) for f in fractions] \
                + ([(1.0, a.miss_work_us, False, False)] if a.miss_work_us > 0 else []) \
                + ([] if a.no_observer else [(1.0, 0.0, True, False)]) \
                + ([] if a.no_graph_inputs or a.container != "processes" else [(1.0, 0.0, False, True)])
            for f, miss, obs, gin in (runs if rnd % 2 == 0 else runs[::-1]):
                r = floor(a.container, a.seconds, Path(tmp) / f"f{f}-{miss}-{obs}-{gin}-{rnd}", extra, f, miss, obs, gin)
                cpu = as_graph_names(r["cpu_us_per_cycle"], a.container)
                cpu.pop("observer", None)   # not a process of the control path
                rows.append(("floor", f + (1e-3 if miss else 0.0) + (2e-3 if obs else 0.0) + (3e-3 if gin else 0.0), rnd,
                             cpu, r))
                print(json.dumps({"round": rnd, "fraction": f, "miss_work_us": miss, "cpu_us": cpu,
                                  "observer": obs, "graph_inputs": gin, "misses": r["deadline_miss_ratio"],
                                  "p50_ms": r["latency_p50_ms"], "p99_ms": r["latency_p99_ms"],
                                  "work": r["settings"]["relay_work_us"], "head_work_us": r["settings"]["head_work_us"]}),
                      flush=True)
    print(f"\n{a.container}, {a.seconds:.0f} s each; CPU per cycle [us] of every process, in all and each")
    print("| round | run | CPU per cycle, all [us] | each | misses | p50 / p99 [ms] |")
    print("|---|---|---|---|---|---|")
    for kind, f, rnd, cpu, r in sorted(rows, key=lambda x: (x[2], x[0] == "walk", x[1] or 0.0)):
        label = "walk (real graph)" if kind == "walk" else f"floor + {f:.2f} x the graph's extra CPU"
        if kind == "floor" and r["settings"].get("miss_work_us"):
            label += f", + {r['settings']['miss_work_us']:.0f} us at a missed tick"
        if kind == "floor" and r["settings"].get("observer"):
            label += ", + an observer on normal scheduling"
        if kind == "floor" and r["settings"].get("graph_inputs"):
            label += ", + the graph's second inputs and outputs"
        miss = r["deadline_miss_ratio"]
        print(f"| {rnd + 1} | {label} | {sum(cpu.values()):.0f} | {', '.join(f'{v:.0f}' for v in cpu.values())} | "
              f"{100 * miss:.2f} % | {r['latency_p50_ms']:.2f} / {r['latency_p99_ms']:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
