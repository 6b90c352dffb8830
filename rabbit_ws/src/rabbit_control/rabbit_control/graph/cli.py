"""`rabbit walk`: bring the graph up and walk (rabbit_control.graph.bringup)."""
from __future__ import annotations

import argparse
import json
from pathlib import Path


def _schedule(text: str):
    try:
        step, gait = text.split(":", 1)
        step = int(step)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected STEP:GAIT (e.g. 30:walk_1p00), got {text!r}") from None
    if step < 0 or not gait.strip():
        raise argparse.ArgumentTypeError(f"expected STEP:GAIT with STEP >= 0 and a gait, got {text!r}")
    return step, gait


def _number(kind: type, lo=None):
    """An argparse ``type``: ``kind`` (int or float; floats finite), at least ``lo`` if given."""
    import math
    what = ("a whole number" if kind is int else "a number") + (f" >= {lo}" if lo is not None else "")

    def parse(text: str):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if (kind is float and not math.isfinite(v)) or (lo is not None and v < lo):
            raise argparse.ArgumentTypeError(f"must be {'a finite number' if kind is float else 'a whole number'}"
                                             f"{f' >= {lo}' if lo is not None else ''}, got {text}")
        return v
    return parse


def _namespace(text: str) -> str:
    from rabbit_runtime.topics import namespace_of
    try:
        return namespace_of(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


_positive_int = _number(int, 1)
_non_negative_int = _number(int, 0)
_non_negative_float = _number(float, 0)
_finite_float = _number(float)


def check_output_paths(args) -> None:
    """--record, --summary, --log-dir checked before any process starts: the parent directory
    exists and is writable, --record ends in .mcap, a file is not a directory (one line, exit 2)."""
    from pathlib import Path
    from rabbit_description.errors import ParameterError

    def parent_ok(opt: str, path: Path) -> None:
        parent = path.parent if str(path.parent) else Path(".")
        if not parent.is_dir():
            raise ParameterError(f"{opt} {path}: the directory {parent} does not exist; create it first")
        writable(opt, path, parent)

    def writable(opt: str, path: Path, directory: Path) -> None:
        import tempfile
        try:   # os.access says yes to root, and nothing of read-only mounts: try it
            with tempfile.TemporaryFile(dir=directory):
                pass
        except OSError as exc:
            raise ParameterError(f"{opt} {path}: the directory {directory} is not writable ({exc.strerror})") from None

    for opt, value, suffix in (("--record", args.record, ".mcap"), ("--summary", args.summary, "")):
        if value is None:
            continue
        p = Path(value)
        if suffix and p.suffix != suffix:
            raise ParameterError(f"{opt} {value}: must end in {suffix}")
        if p.is_dir():
            raise ParameterError(f"{opt} {value}: is a directory")
        parent_ok(opt, p)
    if args.log_dir is not None:
        p = Path(args.log_dir)
        if p.exists() and not p.is_dir():
            raise ParameterError(f"--log-dir {p}: exists and is not a directory")
        try:   # it is created with its parents anyway: now, before any process starts
            p.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ParameterError(f"--log-dir {p}: cannot be created ({exc.strerror})") from None
        writable("--log-dir", p, p)


def register(sub) -> None:
    p = sub.add_parser("walk", help="start the bridge and the control graph, push-start the robot, walk, summarise",
                       description="Start sim_bridge and every control node as separate processes (their ros2 run "
                                   "executables), stand RABBIT in the gait's post-impact posture, push it, walk N steps, "
                                   "print a summary. Every process is ended on exit; each run has its own ROS_DOMAIN_ID "
                                   "(an ROS_DOMAIN_ID in the environment is honoured).")
    p.add_argument("--steps", type=_positive_int, default=100, help="steps to walk (default 100)")
    p.add_argument("--duration", type=_non_negative_float, default=0.0,
                   help="stop after this much sim time [s] (default: no limit)")
    p.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    p.add_argument("--container", choices=("processes", "composed"), default="processes",
                   help="one process per control node, or the four composed in one process")
    p.add_argument("--gait", default="walk_0p75", help="a gait of the library (walk_0p75, ...) or a gait file")
    p.add_argument("--law", choices=("pd", "iol"), default="pd", help="joint PD (the robot's) or I/O linearisation")
    p.add_argument("--feedforward", action="store_true",
                   help="pd law: add the nominal constraint torque u*(theta, theta_dot) (seed eq. 13)")
    p.add_argument("--start", choices=("rest", "orbit"), default="rest",
                   help="rest: push start from the open stance (the seed's); orbit: on the gait's periodic orbit")
    p.add_argument("--push", type=_finite_float, default=115.0, help="forward hip push [N] (default 115, WalkOptions)")
    p.add_argument("--push-duration", type=_non_negative_float, default=0.25,
                   help="push duration [s] (default 0.25)")
    p.add_argument("--record", metavar="FILE.mcap", help="record every topic to this MCAP file")
    p.add_argument("--summary", metavar="FILE.json", help="write the summary JSON here")
    p.add_argument("--switch", type=_schedule, action="append", default=[], metavar="STEP:GAIT",
                   help="switch gait after STEP steps (repeatable); a refused switch ends with a non-zero exit")
    p.add_argument("--switch-best-effort", action="store_true",
                   help="a refused --switch is reported but does not make the exit status non-zero")
    p.add_argument("--torso-offset", type=_finite_float, default=0.0, help="torso lean offset [rad] (+ = faster)")
    p.add_argument("--settle-steps", type=_non_negative_int, default=10,
                   help="steps excluded from the mean speed (push transient)")
    p.add_argument("--timeout", type=_non_negative_float, default=0.0, help="wall-clock limit [s] (default: from --steps)")
    p.add_argument("--degraded-threshold", type=_non_negative_float, default=0.01, metavar="RATIO",
                   help="real time: a run missing more than this fraction of its deadlines is flagged degraded (0.01)")
    p.add_argument("--view", nargs="?", type=int, const=8765, default=None, metavar="PORT",
                   help="serve the running graph to Foxglove (live_view, ws://127.0.0.1:PORT, default 8765)")
    p.add_argument("--stall-timeout", type=_non_negative_float, default=0.0,
                   help="end the run as stalled when the control graph publishes no new phase for this long [s, "
                        "wall time] (default 20 lockstep, 3 real time)")
    p.add_argument("--log-dir", help="where each process's log goes (default out/logs/walk-<time>)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="NODE.PARAM=VALUE",
                   help="set any parameter of any node (repeatable; VALUE in YAML, as ros2's -p), e.g. "
                        "--set sim_bridge.plant_torso_extra_mass_kg=10 --set hzd_controller.pd_kd_hip_nms_rad=12; "
                        "`ros2 run <pkg> <node> --help` lists a node's parameters")
    p.add_argument("--params-file", metavar="FILE.yaml",
                   help="a node-keyed ROS 2 parameters file applied over the walk's own (--set applies after it)")
    p.add_argument("--executor", choices=("events", "single"), default="events")
    p.add_argument("--rt-priority", type=_non_negative_int, default=None, metavar="N",
                   help="real time: SCHED_FIFO priority of the bridge; the control nodes get N-10, the recorder 1, "
                        "the walk monitor stays normal (default 80 where the OS permits SCHED_FIFO, else normal "
                        "scheduling with a note in the summary's `scheduling`; 0 = normal scheduling for all). "
                        "Lockstep always runs on normal scheduling")
    p.add_argument("--namespace", type=_namespace, default="/", metavar="NS",
                   help="run the whole graph in ROS namespace NS (every process with -r __ns:=NS): its topics, "
                        "service and clock under NS (/robot1/rabbit/..., /robot1/clock), so two walks in two "
                        "namespaces share one ROS domain (default /)")
    p.add_argument("--write-params", metavar="FILE.yaml",
                   help="start nothing: write the params file this walk would start its processes from (pose, walk "
                        "start and push in sim time; the bridge not waiting for a start signal), for a graph started "
                        "by hand with `ros2 run <pkg> <node> --ros-args --params-file FILE.yaml`")
    p.add_argument("-q", "--quiet", action="store_true")
    p.set_defaults(func=_run)


def _write_params(args, opt) -> int:
    from rabbit_control.graph.bringup import write_hand_start_params
    from rabbit_description.errors import ParameterError
    for flag, value in (("--record", args.record), ("--summary", args.summary), ("--view", args.view)):
        if value is not None:
            raise ParameterError(f"--write-params starts nothing, so {flag} does not apply")
    path = write_hand_start_params(opt, Path(args.write_params))
    ns = "" if args.namespace == "/" else f" -r __ns:={args.namespace}"
    print(f"rabbit walk: wrote {path}; start each node with `ros2 run <pkg> <node> --ros-args{ns} --params-file {path}`")
    return 0


def _run(args) -> int:
    import sys
    from rabbit_control.graph.bringup import WalkOptions, run_walk
    check_output_paths(args)
    from rabbit_control.graph.scenario import Scenario
    scenario = Scenario(start=args.start, push_force_n=args.push, push_duration_s=args.push_duration,
                        gait_schedule=tuple(args.switch))
    # the special flags are shorthands of --set (applied first, so an explicit --set wins)
    shorthand = ["hzd_controller.pd_feedforward=true"] if args.feedforward else []
    opt = WalkOptions(steps=args.steps, duration_s=args.duration, mode=args.mode, container=args.container,
                      gait=args.gait, law=args.law, scenario=scenario, record=args.record, summary=args.summary,
                      settle_steps=args.settle_steps, timeout_s=args.timeout, stall_timeout_s=args.stall_timeout,
                      log_dir=args.log_dir, view=args.view, degraded_miss_ratio=args.degraded_threshold,
                      torso_offset_rad=args.torso_offset, executor=args.executor, quiet=args.quiet,
                      params_file=args.params_file, sets=shorthand + list(args.sets), namespace=args.namespace,
                      rt_priority=args.rt_priority)
    if args.write_params:
        return _write_params(args, opt)
    s = run_walk(opt)
    keys = ("steps", "fell", "fall_reason", "stall", "degraded", "degraded_reason",
            "mean_speed_mps", "mean_step_length_m", "design_speed_mps",
            "design_step_length_m", "tracking_rms_rad", "cycles", "sim_time_s", "wall_time_s", "deadline_miss_ratio",
            "latency_p50_ms", "latency_p99_ms", "latency_max_ms", "end_reason", "end_cycle", "cycles_after_end",
            "steps_after_end", *(("scheduling",) if opt.mode == "realtime" else ()))
    print(json.dumps({k: s[k] for k in keys if k in s}, indent=2, default=float))
    if s.get("degraded"):
        print(f"rabbit walk: degraded real time: {s['degraded_reason']}; marked: {', '.join(s['degraded_figures'])}",
              file=sys.stderr)
    if s.get("stall"):
        print(f"rabbit walk: stalled: {s['stall']}", file=sys.stderr)
    if s.get("fell"):
        print(f"rabbit walk: fell: {s.get('fall_reason') or 'a fall'}", file=sys.stderr)
    refused = [sw for sw in s.get("gait_switches", []) if not sw.get("accepted")]
    for sw in refused:
        print(f"rabbit walk: --switch {sw['after_step']}:{sw['gait']} refused: {sw['message']}", file=sys.stderr)
    if refused and not args.switch_best_effort:
        return 1
    if s.get("end_reason") in ("stalled", "timeout"):   # the run did not reach its steps or duration
        if s.get("end_reason") == "timeout":
            print(f"rabbit walk: wall-clock limit reached after {s.get('steps', 0)} steps", file=sys.stderr)
        return 1
    return 1 if s["fell"] or s["steps"] < args.steps and not args.duration else 0
