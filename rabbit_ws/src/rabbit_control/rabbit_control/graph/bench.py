"""`rabbit bench`: the 667 Hz path measured, side by side, in one run.

    rabbit bench [--quick] [--json FILE] [--realtime-s 60] [--lockstep-cycles 6000] [--floor-only]

Sections (each arrangement: ``processes`` = one process per control node, ``composed`` =
the four in one control_container; the bridge is its own process in both):

* transport_floor -- what rclpy itself costs here, nothing of the graph running
  (rabbit_control.graph.floor): tiny relay processes of our own, lockstep, the graph's
  types and QoS: ``pingpong_raw`` (two processes, raw CDR), ``ring_raw`` (five processes,
  one per node of the graph, raw CDR at every hop), ``ring_typed`` (the same ring, typed
  messages: rclpy deserialises and serialises at every hop) and ``ring_codec`` (the same
  ring, rabbit_runtime.codec decoding and encoding at every hop): cycles per second, the
  head's loop p50/p99 and CPU per cycle per process, the measurements taking turns in
  rounds. Every lockstep figure of the real graph is also given as ``ratio_to_ring_raw``,
  against a ring_raw measured right before it (``ring_raw_before``), as the transport
  limit is. ``--floor-only`` runs this section alone (it needs none of the graph's nodes).
* transport_baseline -- the same ring of topics (types, sizes, QoS, cycle joins) with
  trivial relays in place of the bridge and the nodes (rabbit_control.graph.relay), in
  lockstep: the transport limit, in cycles per second, with each executor.
* lockstep -- the real graph, walking on the gait's orbit, bridge in lockstep: cycles per
  second; and composed while recording (the recorder's cost).
* realtime -- `rabbit walk --mode realtime` walking for ``--realtime-s`` seconds in each
  arrangement, and composed while recording: deadline-miss ratio (a command that arrives
  after the next tick; the bridge holds the last command), sensor-to-command latency
  p50/p99/max (sensor publication to command reception, both on the bridge's monotonic
  clock), and how it walked (steps, speed, falls) beside the lockstep reference.
  Right before each arrangement's walk, for as long, its real-time floor
  (rabbit_control.graph.floor.realtime_floor: own relay processes computing nothing,
  ticking at 667 Hz, the graph's real-time QoS, the walk's SCHED_FIFO priorities) in the
  arrangement's shape: ``composed`` -> 2 processes (head <-> one relay: bridge <->
  container), ``processes`` -> 5 (head + four relays: one process per node). Keys under
  ``realtime.<arrangement>``: ``floor`` (``processes``, ``ticks``, ``misses``,
  ``deadline_miss_ratio``, ``late``, ``ticks_skipped``, ``latency_p50_ms`` / ``_p99_ms`` /
  ``_max_ms``, ``priorities``, ``tuning``, ...), the walk's own ``ticks_skipped``, ``ticks_late``
  and ``misses_after_late_tick`` (the misses the bridge itself caused: ticks it could not serve,
  and samples it published late, after a plant step longer than the slack), ``miss_ratio_to_floor`` (the walk's
  deadline-miss ratio / the floor's; null when the floor missed no tick), ``floor_goal``
  (the goal: at most twice the floor's misses; ``met``, ``not met``, or ``undefined: the
  floor missed no tick``) and ``floor_goal_met`` (true only when ``met``), and ``cpu_us_per_cycle``:
  the CPU per cycle of each process of the walk (bridge, control processes, the recorder when
  recording, the walk monitor as "monitor (this process)") over its walking window,
  ``cpu_window_cycles`` cycles (``cpu_window_s`` of wall time; rabbit_control.graph.bringup.CpuWindow).
* node_compute_us / plant_step_us -- each core object's step (driver, estimator,
  commutation, controller) and the plant's, timed alone in the offline loop of the same
  cores walking the same gait (rabbit_control.graph.offline): p50/p99 of wall time (and
  of the thread's CPU time) per cycle. The offline walk is also the lockstep reference
  of the realtime walks (message for message what the lockstep graph computes).

Throughput = (cycles between two bridge status messages) / (wall time between their
arrival), after a warm-up; CPU per cycle = each process's user + system time (every thread:
rabbit_control.graph.processes.cpu_ns) over the same window / its cycles. Scheduling: the
real-time runs put the bridge, the control nodes on SCHED_FIFO (``--rt-priority``, where the OS
permits; the JSON says whether it did), the recording walk's recorder too, at RECORDER_RT_PRIORITY
(1, below every control process), but not the walk monitor (see ``priorities``), and the real-time floor's
head and relays at the same priorities as the bridge and the nodes they stand for; lockstep and transport
runs use normal scheduling (throughput has no deadline, and the machine is shared).
Nothing here passes or fails on timing: it prints a table and, with ``--json``, writes
every figure, with the machine's load average: on a shared machine the figures move
from run to run.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Dict, List, Optional

import numpy as np

from rabbit_description.errors import RabbitError
from rabbit_runtime.network import local_graph_environment
from rabbit_control.graph.bringup import RECORDER_RT_PRIORITY, priorities, realtime_scheduling_permitted

ARRANGEMENTS = ("processes", "composed")
EXECUTORS = ("events", "single")
CONTROL_NODES = ("encoder_driver", "estimator", "leg_commutation", "hzd_controller")
REALTIME_FLOOR_PROCESSES = {"composed": 2, "processes": 5}   # an arrangement's shape: the bridge + its control processes
BENCH_PROCESS = "bench (this process)"   # this process's label among the lockstep runs' CPU per cycle
FLOOR_GOAL = 2.0   # real-time goals: at most twice the misses of the real-time floor measured in the same minute


class BenchError(RabbitError):
    """A benchmark run could not be completed (a process died, the graph did not connect or stalled)."""


def _tuning_lines(log_dir: Path) -> Dict[str, str]:
    """What each process of a run said about its tuning (the 'process:' line of its log)."""
    out = {}
    for log in sorted(Path(log_dir).glob("*.log")):
        for line in log.read_text(errors="replace").splitlines():
            if "process: " in line:
                out[log.stem] = line.split("process: ", 1)[1].strip()
                break
    return out


# ---- the ROS harness ------------------------------------------------------------------------
@contextlib.contextmanager
def _graph(log_dir: Path):
    """A private ROS domain, a process group, and a context + node of our own in that domain."""
    import rclpy

    from rabbit_control.graph.domain import allocate_domain_id
    from rabbit_control.graph.processes import ProcessGroup
    with allocate_domain_id() as domain:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        env = local_graph_environment(env)
        with ProcessGroup(log_dir, env=env) as group:
            ctx = rclpy.Context()
            rclpy.init(context=ctx, domain_id=domain)
            node = rclpy.create_node("rabbit_bench", context=ctx)
            executor = rclpy.executors.SingleThreadedExecutor(context=ctx)
            executor.add_node(node)
            try:
                yield SimpleNamespace(domain=domain, group=group, node=node, executor=executor)
            finally:
                executor.shutdown()
                node.destroy_node()
                rclpy.try_shutdown(context=ctx)


def _measure_lockstep(g, cycles: int, *, warmup: int, record: bool, timeout_s: float, container: str) -> dict:
    """Start the bridge (it waits for our signal), then time status messages until ``cycles``."""
    from rabbit_msgs.msg import BridgeStatus

    from rabbit_runtime import topics
    from rabbit_control.graph.bringup import signal_start_when_connected
    from rabbit_control.graph.processes import cpu_us_per_cycle
    from rabbit_runtime.qos import latched_qos

    seen: List[tuple] = []
    g.node.create_subscription(BridgeStatus, topics.SIM_STATUS, lambda m: seen.append((time.monotonic(), int(m.cycle))),
                               latched_qos())
    signal_start_when_connected(g.node, g.executor, g.group, SimpleNamespace(record=record, container=container), [],
                                 timeout_s=60.0)
    deadline = time.monotonic() + timeout_s
    cpu_start = None
    while not seen or seen[-1][1] < cycles:
        g.executor.spin_once(timeout_sec=0.05)
        g.group.check_alive()
        if time.monotonic() > deadline:
            got = seen[-1][1] if seen else 0
            raise BenchError(f"lockstep run stalled: {got} of {cycles} cycles in {timeout_s:.0f} s; "
                             f"logs in {g.group.log_dir}")
        if cpu_start is None and seen and seen[-1][1] >= warmup:
            cpu_start = (seen[-1][1], _cpu_seconds(g.group))
    cpu_end = _cpu_seconds(g.group)
    window = [(t, c) for t, c in seen if c >= warmup]
    (t0, c0), (t1, c1) = window[0], window[-1]
    rates = [(cb - ca) / (tb - ta) for (ta, ca), (tb, cb) in zip(window, window[1:]) if tb > ta]
    cpu_us = cpu_us_per_cycle(cpu_start[1], cpu_end, c1 - cpu_start[0]) if cpu_start else {}
    return {"cycles_per_s": (c1 - c0) / (t1 - t0), "cycles": c1 - c0, "wall_s": t1 - t0,
            "cycles_per_s_min_window": float(min(rates)) if rates else float("nan"),
            "cpu_us_per_cycle": cpu_us}


def _cpu_seconds(group) -> Dict[str, float]:
    """User + system CPU time of each process of the group, and of this one [s] (processes.group_cpu_seconds)."""
    from rabbit_control.graph.processes import group_cpu_seconds
    return group_cpu_seconds(group, BENCH_PROCESS)


def transport_baseline(arrangement: str, executor: str, cycles: int, log_dir: Path, *,
                       local_delivery: bool = True, rt_priority: int = 0) -> dict:
    """The relay ring in lockstep: the transport limit of an arrangement [cycles/s]."""
    from rabbit_control.graph.processes import ros_args
    common = {"mode": "lockstep", "executor": executor}
    prio = priorities(rt_priority)
    nodes = {"use_sim_time": True, **common, **prio.get("encoder_driver", {})}  # as the real nodes: /clock too
    with _graph(log_dir) as g:
        g.group.start("relay_bridge", "rabbit_control", "transport_relay",
                      ["bridge", *ros_args(None, {**common, "wait_for_start": True, "max_cycles": cycles,
                                                  "status_period_cycles": 100, **prio.get("sim_bridge", {})})])
        if arrangement == "processes":
            for n in CONTROL_NODES:
                g.group.start(f"relay_{n}", "rabbit_control", "transport_relay", [n, *ros_args(None, nodes)])
        else:
            extra = [] if local_delivery else ["--no-local-delivery"]
            g.group.start("relay_control", "rabbit_control", "transport_relay",
                          ["control", *extra, *ros_args(None, nodes)])
        return _measure_lockstep(g, cycles, warmup=min(300, cycles // 5), record=False, timeout_s=60 + cycles / 50,
                                 container=arrangement)


def lockstep_throughput(arrangement: str, executor: str, cycles: int, log_dir: Path, *,
                        record: Optional[str] = None, gait: str = "walk_0p75",
                        node_params: Optional[Dict[str, dict]] = None, rt_priority: int = 0) -> dict:
    """The real graph in lockstep, walking from the gait's orbit, for ``cycles`` cycles [cycles/s]."""
    from rabbit_control.graph.bringup import WalkOptions, graph_parameters, start_graph
    from rabbit_control.graph.scenario import Scenario
    from rabbit_control.graph.initial import initial_state
    from rabbit_control.hzd.gait import load_gait, library_gait_path
    from rabbit_description.model import RabbitModel
    from rabbit_description.parameters import load_parameters

    params_file = load_parameters()
    gait_path = str(library_gait_path(gait))
    g_obj = load_gait(gait_path, expected_fingerprint=params_file.fingerprint())
    q0, v0, c0 = initial_state(g_obj, "orbit", RabbitModel(params_file))
    opt = WalkOptions(mode="lockstep", container=arrangement, gait=gait, scenario=Scenario(start="orbit"), executor=executor,
                      record=record, node_params=_merge(priorities(rt_priority), node_params))
    params = graph_parameters(opt, gait_path, q0, v0, c0)
    params["sim_bridge"].update(max_cycles=cycles, status_period_cycles=100)
    with _graph(log_dir) as g:
        start_graph(g.group, opt, params)
        out = _measure_lockstep(g, cycles, warmup=min(300, cycles // 5), record=bool(record),
                                timeout_s=60 + cycles / 20, container=arrangement)
    return out


def _merge(a: Dict[str, dict], b: Optional[Dict[str, dict]]) -> Dict[str, dict]:
    out = {k: dict(v) for k, v in a.items()}
    for k, v in (b or {}).items():
        out.setdefault(k, {}).update(v)
    return out


# ---- real time ---------------------------------------------------------------------------------
def realtime_walk(arrangement: str, seconds: float, log_dir: Path, *, executor: str = "events",
                  record: Optional[str] = None, gait: str = "walk_0p75",
                  node_params: Optional[Dict[str, dict]] = None, rt_priority: int = 0) -> dict:
    """`rabbit walk --mode realtime --start orbit --duration SECONDS` in one arrangement: the bridge's
    deadline misses and latency over the run, how the robot walked, and the CPU per cycle of each of
    its processes and of the walk monitor over the walking window (the walk summary's
    ``cpu_us_per_cycle``, ``cpu_window_cycles``, ``cpu_window_s``; {} and 0 when the walk ended before
    its warm-up, or failed)."""
    from rabbit_control.graph.bringup import WalkOptions, realtime_figures, run_walk
    from rabbit_control.graph.scenario import Scenario
    # rabbit walk's own priorities (bringup.priorities; the recorder at RECORDER_RT_PRIORITY when it records)
    opt = WalkOptions(steps=10**9, duration_s=seconds, mode="realtime", container=arrangement, gait=gait,
                      scenario=Scenario(start="orbit"), record=record, quiet=True, log_dir=str(log_dir), executor=executor,
                      node_params=dict(node_params or {}), timeout_s=60.0 + 3.0 * seconds, rt_priority=int(rt_priority))
    from rabbit_control.graph.processes import LaunchError
    error = None
    try:
        s = run_walk(opt)  # the walk monitor (this process) stays on normal scheduling: see priorities()
    except LaunchError as exc:  # e.g. the plant raised (the bridge exits): keep what the bridge counted
        error = str(exc).splitlines()[0] + " " + str(exc).splitlines()[-1]
        try:
            s = {"bridge_final": json.loads((Path(log_dir) / "bridge_final.json").read_text()), "fell": None}
        except (OSError, ValueError):
            raise BenchError(f"realtime run ({arrangement}) failed and left no bridge counters: {exc}") from None
    final = s.get("bridge_final") or {}
    if not final or int(final.get("realtime_ticks") or 0) <= 0:
        raise BenchError(f"realtime run ({arrangement}) produced no bridge counters; logs in {log_dir}")
    rt = realtime_figures(final)  # the same definition as rabbit walk's summary
    out = {"cycles": int(final["cycle"]), "ticks": rt["realtime_ticks"],
           "deadline_miss_ratio": rt["deadline_miss_ratio"],
           "commands_late": int(final["commands_late"]), "commands_missing": int(final["commands_missing"]),
           # the part of the misses the bridge itself caused (a long plant step at an impact: pacing.RealtimePacer)
           "ticks_skipped": int(final.get("realtime_ticks_skipped") or 0),
           "ticks_late": int(final.get("realtime_ticks_late") or 0),
           "misses_after_late_tick": int(final.get("misses_after_late_tick") or 0),
           "latency_p50_ms": rt["latency_p50_ms"], "latency_p99_ms": rt["latency_p99_ms"],
           "latency_max_ms": rt["latency_max_ms"], "latency_samples": rt["latency_samples"],
           "plant_step_p99_us": final.get("step_time_p99_us"),
           "walk": {k: s.get(k) for k in ("steps", "fell", "fall_reason", "mean_speed_mps", "mean_step_length_m",
                                          "tracking_rms_rad", "sim_time_s", "end_reason")},
           # every process of the walk and its monitor, over the walking window (bringup.CpuWindow)
           "cpu_us_per_cycle": dict(s.get("cpu_us_per_cycle") or {}),
           "cpu_window_cycles": int(s.get("cpu_window_cycles") or 0),
           "cpu_window_s": float(s.get("cpu_window_s") or 0.0)}
    if record:
        rec = s.get("recording") or {}
        out["recording"] = {"lost": rec.get("lost"), "messages": sum((rec.get("recorded") or {}).values())}
    out["tuning"] = _tuning_lines(log_dir)
    if error:
        out["error"] = error  # the figures above cover the run up to it
    return out


def against_floor(walk_miss_ratio: float, floor: dict) -> dict:
    """A walk's deadline-miss ratio against its real-time floor: the ratio and the goal (at most
    FLOOR_GOAL times the floor's). A floor that missed no tick gives no ratio (a walk with misses
    would be infinitely worse, one without 0/0): the goal is then undefined, and not met."""
    fm = floor["deadline_miss_ratio"]
    if not fm > 0:
        return {"floor": floor, "miss_ratio_to_floor": None, "floor_goal": "undefined: the floor missed no tick",
                "floor_goal_met": False}
    ratio = walk_miss_ratio / fm
    met = ratio <= FLOOR_GOAL
    return {"floor": floor, "miss_ratio_to_floor": ratio, "floor_goal": "met" if met else "not met",
            "floor_goal_met": met}


# ---- compute of the cores, offline ---------------------------------------------------------------
def core_compute(steps: int, *, gait: str = "walk_0p75") -> dict:
    """Each core's step and the plant's, timed alone, in the offline loop walking ``steps`` steps from
    the gait's orbit: p50/p99 [us] of wall and thread-CPU time per cycle; and the walk's figures."""
    from rabbit_control.graph.offline import OfflineRun
    from rabbit_control.hzd.gait import load_gait, library_gait_path
    from rabbit_description.parameters import load_parameters

    params = load_parameters()
    from rabbit_control.graph.scenario import Scenario
    run = OfflineRun(load_gait(library_gait_path(gait), expected_fingerprint=params.fingerprint()), params,
                     scenario=Scenario(start="orbit"), settle_steps=min(4, max(1, steps // 3)))
    samples: Dict[str, List[tuple]] = {}

    def timed(name: str, fn):
        acc = samples.setdefault(name, [])
        wall, cpu = time.perf_counter_ns, time.thread_time_ns

        def wrapper(*args, **kwargs):
            w0, c0 = wall(), cpu()
            out = fn(*args, **kwargs)
            acc.append((wall() - w0, cpu() - c0))
            return out
        return wrapper

    for name, obj in (("encoder_driver", run.driver), ("estimator", run.estimator),
                      ("leg_commutation", run.commutation), ("hzd_controller", run.controller)):
        obj.step = timed(name, obj.step)
    run.sim.step = timed("plant", run.sim.step)
    import gc
    gc.collect()
    gc.freeze()  # as the nodes do after start-up (rabbit_runtime.process.tune_process)
    summary = run.run(steps=steps, max_time_s=2.0 + steps * 1.0)
    out = {}
    for name, acc in samples.items():
        a = np.asarray(acc[20:] if len(acc) > 40 else acc, dtype=float) / 1e3  # skip the first cycles (caches)
        out[name] = {"p50": float(np.percentile(a[:, 0], 50)), "p99": float(np.percentile(a[:, 0], 99)),
                     "max": float(a[:, 0].max()), "cpu_p50": float(np.percentile(a[:, 1], 50)),
                     "cpu_p99": float(np.percentile(a[:, 1], 99)), "cycles": int(a.shape[0])}
    walk = {k: summary.get(k) for k in ("steps", "fell", "mean_speed_mps", "mean_step_length_m", "tracking_rms_rad",
                                        "sim_time_s")}
    return {"cores": {k: out[k] for k in CONTROL_NODES}, "plant": out["plant"], "walk": walk}


# ---- the whole bench ----------------------------------------------------------------------------
def run_bench(*, quick: bool = False, out_dir: Optional[Path] = None, realtime_s: Optional[float] = None,
              lockstep_cycles: Optional[int] = None, arrangements=ARRANGEMENTS, rt_priority: int = 80,
              floor_only: bool = False, progress=print, quiet: bool = False, progress_stream=None) -> dict:
    """Every section, in one run; returns the figures (the JSON of ``--json``).

    ``progress`` is told each measurement as it starts; a ``rabbit_control.progress.ProgressLine``
    of the measurements this run will make (to ``progress_stream``, default stderr; ``quiet``: none)
    counts them, with total, rate and ETA: the run is a plan, a list of measurements made first and
    then run in order, and the line's total is its length."""
    from rabbit_control.graph.floor import describe_floor, realtime_floor, transport_floor
    from rabbit_control.graph.bringup import bridge_command_poll
    from rabbit_control.progress import ProgressLine
    out_dir = Path(out_dir or Path("out") / "bench" / time.strftime("bench-%Y%m%d-%H%M%S"))
    out_dir.mkdir(parents=True, exist_ok=True)
    n_lock = lockstep_cycles or (800 if quick else 6000)
    n_single = 300 if quick else 1000          # the SingleThreadedExecutor ring is slow: fewer cycles
    t_rt = realtime_s or (3.0 if quick else 60.0)
    steps = 3 if quick else 30
    load0 = os.getloadavg()
    t0 = time.monotonic()
    say = progress
    permitted = realtime_scheduling_permitted()
    if rt_priority and permitted != "permitted":
        say(f"real-time scheduling {permitted}: every run uses normal scheduling")
        rt_priority = 0
    res: dict = {"quick": quick, "machine": {"cpus": os.cpu_count(), "load_average_start": list(load0)},
                 "settings": {"lockstep_cycles": n_lock, "realtime_s": t_rt, "offline_steps": steps,
                              "executor": "events", "gait": "walk_0p75", "start": "orbit",
                              "realtime_scheduling": permitted, "realtime_runs_rt_priority": rt_priority,
                              "realtime_runs_priorities": priorities(rt_priority),
                              "realtime_recording_walk_recorder_priority": RECORDER_RT_PRIORITY if rt_priority > 0 else 0,
                              "realtime_composed_command_poll_s": list(bridge_command_poll("composed", "realtime")),
                              "lockstep_runs": "normal scheduling (throughput has no deadline; the machine "
                                               "is shared)"},
                 "transport_baseline": {}, "lockstep": {}, "realtime": {}, "recorder": {}}

    # The plan: every measurement of this run, in the order it runs, as (what it measures, how).
    plan: List[tuple] = []

    def measurement(label: str):
        def add(fn):
            plan.append((label, fn))
            return fn
        return add

    # The floor first: it depends on nothing of the graph (its own relay processes), in the graph's
    # DDS environment (local_graph_environment, as _graph gives the real graph).
    @measurement(describe_floor(quick=quick))
    def _floor():
        res["transport_floor"] = transport_floor(out_dir / "floor", quick=quick, environment=local_graph_environment)

    before: Dict[str, dict] = {}

    def ring_raw_before(r: dict, name: str) -> None:
        """A real-graph lockstep figure against the raw ring measured right before it (cf. the transport limit)."""
        r["ring_raw_before"] = before[name]
        r["ratio_to_ring_raw"] = r["cycles_per_s"] / before[name]["cycles_per_s"]

    def measure_ring_raw(name: str) -> None:
        @measurement(f"transport floor: ring_raw right before lockstep {name}")
        def _ring_raw():
            before[name] = transport_floor(out_dir / f"floor-before-{name}", quick=quick, measurements=("ring_raw",),
                                           rounds=1, environment=local_graph_environment)["ring_raw"]

    if not floor_only:
        @measurement(f"node compute: offline loop of the cores, {steps} steps")
        def _compute():
            comp = core_compute(steps)
            res["node_compute_us"], res["plant_step_us"], res["offline_reference"] = (comp["cores"], comp["plant"],
                                                                                      comp["walk"])

        # Each arrangement's transport limit right before its real graph: the other jobs of a shared
        # machine come and go, and a ratio of two figures taken minutes apart would measure that.
        baselines: Dict[str, dict] = {}

        def baseline(arr: str, ex: str, cycles: int) -> None:
            @measurement(f"transport baseline: {arr}, {ex} executor, {cycles} cycles")
            def _baseline():
                tb = baselines.setdefault(arr, {})
                tb[ex] = transport_baseline(arr, ex, cycles, out_dir / f"transport-{arr}-{ex}")
                res["transport_baseline"][arr] = {**tb["events"], "round_trip_ms": 1e3 / tb["events"]["cycles_per_s"],
                                                  "by_executor": {e: v["cycles_per_s"] for e, v in tb.items()}}

        for arr in arrangements:
            baseline(arr, "events", n_lock)
            measure_ring_raw(arr)

            @measurement(f"lockstep: {arr}, {n_lock} cycles")
            def _lockstep(arr=arr):
                r = lockstep_throughput(arr, "events", n_lock, out_dir / f"lockstep-{arr}")
                r["ratio_to_transport"] = r["cycles_per_s"] / baselines[arr]["events"]["cycles_per_s"]
                ring_raw_before(r, arr)
                res["lockstep"][arr] = r
            for ex in (() if quick else EXECUTORS[1:]):
                baseline(arr, ex, n_single)
        composed = "composed" if "composed" in arrangements else arrangements[0]
        measure_ring_raw(f"{composed}_recording")

        @measurement(f"lockstep: {composed}, recording, {n_lock} cycles")
        def _lockstep_recording():
            rec = lockstep_throughput(composed, "events", n_lock, out_dir / f"lockstep-{composed}-recording",
                                      record=str(out_dir / f"lockstep-{composed}.mcap"))
            ring_raw_before(rec, f"{composed}_recording")
            res["lockstep"][f"{composed}_recording"] = rec

        floors: Dict[str, dict] = {}

        def realtime(arr: str, recording: bool) -> None:
            """The real-time floor of ``arr``'s shape, then its walk, as long, right after it: two measurements."""
            name, what = (f"{arr}_recording", f"the {arr} recording walk") if recording else (arr, f"the {arr} walk")
            shape = REALTIME_FLOOR_PROCESSES[arr]
            log = f"{arr}-recording" if recording else arr

            @measurement(f"real-time floor: {shape} processes, {t_rt:.0f} s, right before {what}")
            def _floor_rt():
                poll = bridge_command_poll(arr, "realtime")   # the head polls as this walk's bridge does
                floor = realtime_floor(shape, t_rt, out_dir / f"realtime-floor-{log}", priorities=priorities(rt_priority),
                                       environment=local_graph_environment, command_poll_from_s=poll[0],
                                       command_poll_s=poll[1])
                floor["tuning"] = _tuning_lines(out_dir / f"realtime-floor-{log}")
                floors[name] = floor

            @measurement(f"realtime: {arr}, recording, {t_rt:.0f} s" if recording else f"realtime: {arr}, {t_rt:.0f} s")
            def _walk_rt():
                r = realtime_walk(arr, t_rt, out_dir / f"realtime-{log}", rt_priority=rt_priority,
                                  **({"record": str(out_dir / f"realtime-{arr}.mcap")} if recording else {}))
                if not recording:
                    r["latency_p50_ratio_to_transport"] = (r["latency_p50_ms"]
                                                           / res["transport_baseline"][arr]["round_trip_ms"])
                r.update(against_floor(r["deadline_miss_ratio"], floors[name]))
                res["realtime"][name] = r

        for arr in arrangements:
            realtime(arr, recording=False)
        realtime(composed, recording=True)

    meter = ProgressLine("bench", len(plan), "measurements", quiet=quiet, stream=progress_stream)
    for done, (label, run) in enumerate(plan):   # each: one measurement starting
        meter.clear()
        say(label)
        meter.update(done, label, force=True)
        run()
    meter.update(len(plan), force=True)
    meter.close()
    if floor_only:
        for k in ("transport_baseline", "lockstep", "realtime", "recorder"):
            del res[k]
    else:
        rec, rt_rec = res["lockstep"][f"{composed}_recording"], res["realtime"][f"{composed}_recording"]
        base_l, base_r = res["lockstep"][composed], res["realtime"][composed]
        res["recorder"] = {
            "arrangement": composed,
            "lockstep_cycles_per_s": {"without": base_l["cycles_per_s"], "with": rec["cycles_per_s"]},
            "lockstep_slowdown": base_l["cycles_per_s"] / rec["cycles_per_s"],
            "recorder_cpu_us_per_cycle": rec["cpu_us_per_cycle"].get("recorder"),
            "realtime_deadline_miss_ratio": {"without": base_r["deadline_miss_ratio"],
                                             "with": rt_rec["deadline_miss_ratio"]},
            "realtime_latency_p99_ms": {"without": base_r["latency_p99_ms"], "with": rt_rec["latency_p99_ms"]},
        }
    res["machine"]["load_average_end"] = list(os.getloadavg())
    res["wall_s"] = time.monotonic() - t0
    res["out_dir"] = str(out_dir)
    return res


def format_floor(fl: dict) -> str:
    """The transport floor's figures as a table."""
    rows = [("transport floor (own relays, lockstep)", "processes", "cycles/s", "loop p50 / p99 [us]",
             "CPU per cycle [us]: total (per process)")]
    for k in ("pingpong_raw", "ring_raw", "ring_typed", "ring_codec"):
        if k in fl:
            v = fl[k]
            rows.append((k, str(v["processes"]), f"{v['cycles_per_s']:.0f}",
                         f"{v['loop_p50_us']:.0f} / {v['loop_p99_us']:.0f}",
                         f"{v['cpu_us_per_cycle_total']:.0f} (" + ", ".join(f"{c:.0f}" for c in v["cpu_us_per_cycle"].values())
                         + ")"))
    w = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = ["| " + " | ".join(c.ljust(w[i]) for i, c in enumerate(row)) + " |" for row in rows]
    lines.insert(1, "|" + "|".join("-" * (n + 2) for n in w) + "|")
    return "\n".join(lines)


def format_table(r: dict) -> str:
    """The figures as the table of docs/PERFORMANCE.md."""
    if "lockstep" not in r:  # --floor-only
        m = r["machine"]
        return format_floor(r["transport_floor"]) + (f"\n\n{m['cpus']} CPUs, load average {m['load_average_start'][0]:.2f} "
                                                     f"at the start, {m['load_average_end'][0]:.2f} at the end; "
                                                     f"{r['wall_s']:.0f} s")
    arrs = [a for a in ARRANGEMENTS if a in r["lockstep"]]
    comp = "composed" if "composed" in arrs else arrs[0]
    f = lambda x, spec=".0f": "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)  # noqa
    rows = [("figure", *arrs)]
    tb, ls, rt = r["transport_baseline"], r["lockstep"], r["realtime"]
    rows.append(("transport limit, relay ring, lockstep [cycles/s]", *[f(tb[a]["cycles_per_s"]) for a in arrs]))
    for ex in EXECUTORS:
        if all(ex in tb[a]["by_executor"] for a in arrs):
            rows.append((f"  ... with the {ex} executor", *[f(tb[a]["by_executor"][ex]) for a in arrs]))
    rows.append(("lockstep, real graph [cycles/s]", *[f"{f(ls[a]['cycles_per_s'])} ({ls[a]['ratio_to_transport']:.2f}x limit)"
                                                       for a in arrs]))
    rows.append(("  ... / raw ring of 5 processes measured right before", *[
        f"{ls[a]['ratio_to_ring_raw']:.2f} (ring {f(ls[a]['ring_raw_before']['cycles_per_s'])})" for a in arrs]))
    cpu_text = lambda cpu: ", ".join(f"{k.split(' ')[0]} {v:.0f}" for k, v in cpu.items())  # noqa: E731
    for a in arrs:
        rows.append((f"  CPU per cycle [us], {a}", *[cpu_text(ls[a]["cpu_us_per_cycle"]) if b == a else "" for b in arrs]))
    rows.append(("lockstep while recording [cycles/s]", *[
        f"{f(ls[f'{comp}_recording']['cycles_per_s'])} ({ls[f'{comp}_recording']['ratio_to_ring_raw']:.2f}x raw ring)"
        if a == comp else "-" for a in arrs]))
    secs = r["settings"]["realtime_s"]
    prio = r["settings"]["realtime_runs_rt_priority"]
    sched = f"SCHED_FIFO {prio}" if prio else "normal scheduling"
    rows.append((f"realtime {secs:.0f} s ({sched}): deadline misses",
                 *[f"{rt[a]['deadline_miss_ratio'] * 100:.2f} %" for a in arrs]))
    rows.append(("  ... of them the bridge's own: ticks skipped + after a late tick", *[
        f"{rt[a].get('ticks_skipped', 0)} + {rt[a].get('misses_after_late_tick', 0)} of {rt[a]['commands_missing']} "
        f"({rt[a].get('ticks_late', 0)} ticks late)" for a in arrs]))
    rows.append(("  latency p50 / p99 / max [ms]", *[f"{f(rt[a]['latency_p50_ms'], '.2f')} / {f(rt[a]['latency_p99_ms'], '.2f')}"
                                                     f" / {f(rt[a]['latency_max_ms'], '.2f')}" for a in arrs]))
    rows.append((f"  real-time floor right before, {secs:.0f} s: processes; misses", *[
        f"{rt[a]['floor']['processes']}; {rt[a]['floor']['deadline_miss_ratio'] * 100:.2f} % "
        f"({rt[a]['floor']['misses']} of {rt[a]['floor']['ticks']})" for a in arrs]))
    rows.append(("  floor latency p50 / p99 / max [ms]", *[
        f"{f(rt[a]['floor']['latency_p50_ms'], '.2f')} / {f(rt[a]['floor']['latency_p99_ms'], '.2f')} / "
        f"{f(rt[a]['floor']['latency_max_ms'], '.2f')}" for a in arrs]))
    rows.append((f"  misses / floor's (goal <= {FLOOR_GOAL:g}x)", *[
        (f"{rt[a]['miss_ratio_to_floor']:.2f}x: " if rt[a]["miss_ratio_to_floor"] is not None else "")
        + rt[a]["floor_goal"] for a in arrs]))
    rows.append(("  latency p50 / transport round trip", *[f(rt[a]["latency_p50_ratio_to_transport"], ".2f") for a in arrs]))
    walk = lambda x: (f"{x['cycles']}; {x['walk']['steps']}; {f(x['walk']['mean_speed_mps'], '.3f')}; "  # noqa: E731
                      f"{'fell' if x['walk']['fell'] else 'no'}") if "error" not in x \
        else f"{x['cycles']}; ended: {x['error'][-60:]}"
    rows.append(("  cycles; steps the monitor saw; speed [m/s]; fell", *[walk(rt[a]) for a in arrs]))

    def rt_cpu(x: dict) -> str:
        """A real-time walk's (or floor's) CPU per cycle of each process, and their total (to set against
        what the machine has in a cycle: CPUs x 1.5 ms)."""
        cpu = x.get("cpu_us_per_cycle") or {}
        return f"{cpu_text(cpu)} (total {sum(cpu.values()):.0f})" if cpu else "-"

    def rt_cpu_rows(x: dict, arr: str, label: str) -> None:
        """Under a real-time walk (``arr``'s column): its CPU per cycle, and its floor's when the floor has it."""
        rows.append((f"  CPU per cycle [us]{label}", *[rt_cpu(x) if b == arr else "" for b in arrs]))
        if "cpu_us_per_cycle" in (x.get("floor") or {}):
            rows.append((f"  ... its real-time floor's{label}", *[rt_cpu(x["floor"]) if b == arr else "" for b in arrs]))

    for a in arrs:
        rt_cpu_rows(rt[a], a, f", {a}")
    rr = rt[f"{comp}_recording"]
    rows.append(("realtime while recording: miss ratio; p99 [ms]",
                 *[f"{rr['deadline_miss_ratio'] * 100:.2f} %; {f(rr['latency_p99_ms'], '.2f')}" if a == comp else "-"
                   for a in arrs]))
    rows.append(("  its real-time floor right before: misses; p99 [ms]; walk / floor",
                 *[(f"{rr['floor']['deadline_miss_ratio'] * 100:.2f} % ({rr['floor']['misses']} of {rr['floor']['ticks']}); "
                    f"{f(rr['floor']['latency_p99_ms'], '.2f')}; "
                    + (f"{rr['miss_ratio_to_floor']:.2f}x: " if rr["miss_ratio_to_floor"] is not None else "")
                    + rr["floor_goal"]) if a == comp and "floor" in rr else "-" for a in arrs]))
    rows.append(("  cycles; steps the monitor saw; speed [m/s]; fell", *[walk(rr) if a == comp else "-" for a in arrs]))
    rt_cpu_rows(rr, comp, "")
    lost = (rr.get("recording") or {}).get("lost") or {}
    if lost:
        rows.append(("  recorder: messages lost of a per-cycle topic (max)",
                     *[f"{max(lost.values())} of {rr['cycles']}" if a == comp else "-" for a in arrs]))
    w = [max(len(str(row[i])) for row in rows) for i in range(len(rows[0]))]
    lines = ["| " + " | ".join(str(c).ljust(w[i]) for i, c in enumerate(row)) + " |" for row in rows]
    lines.insert(1, "|" + "|".join("-" * (n + 2) for n in w) + "|")
    lines += ["", format_floor(r["transport_floor"])]
    ref = r["offline_reference"]
    lines += ["", f"lockstep reference (offline loop of the same cores): {ref['steps']} steps, "
                  f"{f(ref['mean_speed_mps'], '.3f')} m/s, tracking RMS {f(ref['tracking_rms_rad'], '.4f')} rad",
              "", "| core (offline loop) | p50 [us] | p99 [us] | CPU p50 [us] | CPU p99 [us] |", "|---|---|---|---|---|"]
    for name, v in [*r["node_compute_us"].items(), ("plant step", r["plant_step_us"])]:
        lines.append(f"| {name} | {v['p50']:.1f} | {v['p99']:.1f} | {v['cpu_p50']:.1f} | {v['cpu_p99']:.1f} |")
    m = r["machine"]
    lines += ["", f"{m['cpus']} CPUs, load average {m['load_average_start'][0]:.2f} at the start, "
                  f"{m['load_average_end'][0]:.2f} at the end; {r['wall_s']:.0f} s"]
    return "\n".join(lines)


# ---- the command ------------------------------------------------------------------------------
def register(sub) -> None:
    p = sub.add_parser("bench", help="measure the 667 Hz path: transport limit, lockstep throughput, real-time "
                                     "deadline misses and latency, per-node compute, plant step, recorder cost",
                       description=__doc__.split("\n\n", 1)[0])
    p.add_argument("--quick", action="store_true", help="short runs (CI): a few seconds each")
    p.add_argument("--json", metavar="FILE", help="write every figure to this JSON file")
    p.add_argument("--realtime-s", type=float, default=None, help="seconds of real-time walking per arrangement, "
                                                                  "and of its real-time floor right before it "
                                                                  "(default 60; --quick: 3)")
    p.add_argument("--lockstep-cycles", type=int, default=None, help="cycles per lockstep run (default 6000; "
                                                                     "--quick: 800)")
    p.add_argument("--out-dir", help="logs and recordings (default out/bench/bench-<time>)")
    p.add_argument("--floor-only", action="store_true",
                   help="only the transport floor (own relay processes: raw ping-pong, raw/typed/codec rings)")
    p.add_argument("--rt-priority", type=int, default=80, metavar="N",
                   help="real-time runs: SCHED_FIFO priority of the bridge (control nodes N-10; the recording "
                        "walk's recorder 1; the walk monitor stays normal) where the OS permits; 0 = normal "
                        "scheduling for all (default 80). Lockstep runs always use normal scheduling")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress: neither the line per measurement nor the count of measurements with "
                        "ETA on stderr; the table (and --json) only")
    p.set_defaults(func=_run)


def _run(args) -> int:
    res = run_bench(quick=args.quick, out_dir=Path(args.out_dir) if args.out_dir else None,
                    realtime_s=args.realtime_s, lockstep_cycles=args.lockstep_cycles, rt_priority=args.rt_priority,
                    floor_only=args.floor_only, quiet=args.quiet,
                    progress=(lambda m: None) if args.quiet else (lambda m: print(f"  {m}", flush=True)))
    print(format_table(res))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(res, indent=2, default=float) + "\n")
        print(f"figures written to {args.json}")
    return 0
