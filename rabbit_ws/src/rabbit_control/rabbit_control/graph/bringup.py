"""`rabbit walk`: the bridge and every node as separate processes (through their `ros2 run`
executables), a push start, N steps, a summary -- and no orphans.

Sequence: allocate a ROS domain (or honour ROS_DOMAIN_ID); start sim_bridge, the four
control nodes (``processes``: one process each; ``composed``: one control_container
process) and, with ``record``, the recorder; wait until the graph answers (the bridge's
status shows commands applied); the robot stands in the gait's post-impact posture,
walking is enabled and the hip is pushed at scheduled sim times (so a lockstep run is
reproducible); watch steps, falls and speed on the truth and phase topics; stop every
process; write the summary.

Lockstep: the monitor (this process, normal scheduling) holds the loop like the recorder does.
It says on /rabbit/monitor/progress how many samples it has consumed (truth, phase, controller
status and command of each), every ``topics.PROGRESS_EVERY``, and the bridge holds sample k while it is
more than ``monitor_window_cycles`` (``MONITOR_WINDOW_CYCLES``) behind: a starved monitor delays
the walk and loses nothing. When the monitor decides the walk is over (steps, fall, duration) it
stops reporting progress -- so the bridge publishes at most the window past the last report -- and
tells the bridge to stop (/rabbit/sim/stop: no further sample). It consumes everything until the
graph is quiet and, when recording, waits until the recorder has written every sample, while the
writers are still up to deliver what it lacks; then the bridge is stopped and its final counters say
how many samples it published: the monitor has consumed exactly the samples the recording holds.

The walk ends where the user asked (graph/monitor.py): at the Nth step's impact (``--steps N``), the
first phase at or past ``--duration``, or a fall -- the summary's ``end_cycle``. Its steps and every
figure made of them stop there, whatever the bridge published after the decision (in lockstep up to
the window + 1 samples, more than a step: the 101st impact of a 100-step walk could land in it). What
the recording holds past the end is said apart: ``cycles_after_end`` samples (``cycles`` and
``sim_time_s`` count them: the recording's extent) and ``steps_after_end`` impacts, at
``impact_cycles_after_end``; `rabbit report` on the recording counts ``steps + steps_after_end``.

Real time: nothing holds the loop (best effort). When the monitor decides, it stops the bridge at once
(SIGTERM: its loop ends within a tick; a best-effort sample is never sent again, so nothing needs the
bridge up) and consumes what arrives until the graph is quiet. The bridge has then run past the end for
as long as the monitor lagged (a few samples: 2-7 in 5 s walks here, against 157-226 when it was stopped
with the rest of the graph, 0.3 s and more after the decision): ``cycles_after_end`` is every sample it
published past ``end_cycle`` (its final counters: a sample counts once its sensor message is handed to
the middleware, so a SIGTERM between its topics leaves the count what the recording holds), what a
recording holds past the end; ``steps_after_end`` the impacts among them the monitor saw (a real-time
monitor can miss a phase: ``monitor.phase_gaps``).

Both modes: the summary's ``cpu_us_per_cycle`` is the CPU per cycle of every process the walk started
and of the monitor, over the walking window, up to the decision (``CpuWindow``).
"""
from __future__ import annotations

import functools
import json
import os
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from rabbit_runtime import topics
from rabbit_runtime.network import local_graph_environment
from rabbit_control.graph.domain import allocate_domain_id
from rabbit_control.graph.initial import initial_state
from rabbit_control.graph.monitor import WalkMonitor
from rabbit_control.graph.processes import (LaunchError, ProcessGroup, cpu_us_per_cycle, group_cpu_seconds,
                                            ros_args)
from rabbit_control.graph.scenario import Scenario
from rabbit_control.hzd.gait import gait_library_dir, load_gait, library_gait_path
from rabbit_control.nodes.specs import CONTROL_NODES, graph_specs
from rabbit_control.recording.metadata import GRAPH_METADATA
from rabbit_description.errors import ParameterError, RabbitError
from rabbit_description.model import RabbitModel
from rabbit_description.parameters import load_parameters
from rabbit_runtime.settings import check_node_parameters
from rabbit_sim_bridge.config import CONTACT_NAMES

# Lockstep flow control of the walk monitor (module docstring): the window [samples] `rabbit walk` gives
# the bridge (its parameter monitor_window_cycles), well inside the control path's keep-last 2000
# (rabbit_runtime.qos.LOCKSTEP_DEPTH); it reports its progress every topics.PROGRESS_EVERY samples.
MONITOR_WINDOW_CYCLES = 400
# Real time, composed: the bridge polls its executor for the command answering its sample, from
# COMPOSED_COMMAND_POLL_FROM_S to COMPOSED_COMMAND_POLL_S after the sample [s] (its parameters
# command_poll_from_s and command_poll_s; the pre-tick spin, spin_margin_s 0.3 ms, follows): a polled
# command is taken as it comes, a blocking wait costs the wake-up of a CPU. Before the window it blocks
# (the container's answer takes 0.45 ms p10). The container has the other CPU. Processes: off (the four
# node processes need both CPUs while the bridge waits). docs/PERFORMANCE.md, "The bridge polls for its
# command (composed)".
COMPOSED_COMMAND_POLL_FROM_S = 0.0003
COMPOSED_COMMAND_POLL_S = 0.0012


def bridge_command_poll(container: str, mode: str) -> Tuple[float, float]:
    """(command_poll_from_s, command_poll_s) of the bridge for this arrangement and mode: the composed
    real-time window, (0, 0) (off) otherwise. rabbit walk's parameters and the bench's floor of the
    same shape both take it from here."""
    if mode == "realtime" and container == "composed":
        return COMPOSED_COMMAND_POLL_FROM_S, COMPOSED_COMMAND_POLL_S
    return 0.0, 0.0


# CPU per cycle of the walk's processes (the summary's cpu_us_per_cycle): over the walking window, from
# the first phase cycle the monitor sees CPU_WARMUP_CYCLES past its first phase (start-up, discovery and
# the first samples left out) to the walk's decision; this process under MONITOR_PROCESS.
CPU_WARMUP_CYCLES = 200
MONITOR_PROCESS = "monitor (this process)"
BRIDGE_FINAL = "bridge_final.json"   # the bridge's final counters, in the run's log directory
PUBLISHED = "published-{node}.json"   # a control node's publications per topic at exit (publication_counts_file)

# The recorder's SCHED_FIFO priority in a real-time walk that records (the lowest: below every control
# process, above the normal-scheduled rest). On normal scheduling next to a SCHED_FIFO control path it
# is starved for tenths of a second at a time and the middleware drops what it cannot take (composed,
# 20 s, 3 runs each, alternating: the summary counted 326-1791 short on the worst topic at normal
# scheduling, the bridge's topics included; at priority 1, 15-29, and none on the bridge's topics: in the
# run read back, every cycle missing was missing from all six of the container's topics while the
# bridge's sample of it was there -- the container skipped it (best effort, depth 1), the recorder lost
# nothing; deadline misses 0.51-0.94 % normal, 0.49-0.75 % at priority 1). It costs ~40 us of CPU per message
# (take loop + append), ~0.35 CPU at 13 topics x 667 Hz: under the kernel's RT budget with the control path.
RECORDER_RT_PRIORITY = 1


def priorities(rt_priority: int, *, record: bool = False) -> Dict[str, dict]:
    """Per-node SCHED_FIFO priorities (rabbit_runtime.process.tune_process): the bridge highest, the control
    nodes 10 below, the recorder (``record``) at RECORDER_RT_PRIORITY; 0 = normal scheduling for all. The
    walk monitor stays on normal scheduling: on SCHED_FIFO (priority 50) it pushed the real-time tasks past the kernel's RT budget
    (sched_rt_runtime_us: 95 % of each second), whose throttling then stalled the whole control path
    (latency max 52-62 ms in 15 s runs, 19-23 ms without). At normal scheduling it keeps up with the walk
    since 7f5d461: it takes its four per-cycle streams raw, decoded by the codec (bringup.MonitorTakes,
    2-3 us a message instead of ~120 us of executor dispatch), and saw 39 of 39 steps in 20 s walks
    (docs/PERFORMANCE.md, "One process per node in real time", item 6); before, starved, it fell seconds
    behind and counted fewer steps than were walked. A best-effort phase message it never received is
    counted in the summary's ``monitor.phase_gaps``; on a machine loaded by other jobs its decision can
    still come late (a 3 s --quick recording walk at a load average of 5-7 ran to 6.1 s of sim time).
    A recording walk adds the recorder at RECORDER_RT_PRIORITY (``realtime_walk``; the recorder of
    2026-12-13, 2.2 ms of CPU per cycle, tripped the RT budget on SCHED_FIFO; today's take loop costs a
    fifth of that)."""
    if rt_priority <= 0:
        return {}
    out = {"sim_bridge": {"realtime_priority": rt_priority},
           **{n: {"realtime_priority": max(1, rt_priority - 10)} for n in CONTROL_NODES}}
    if record:
        out["recorder"] = {"realtime_priority": RECORDER_RT_PRIORITY}
    return out


@functools.lru_cache(maxsize=1)
def realtime_scheduling_permitted() -> str:
    """Whether this process may use SCHED_FIFO (tried on itself, then undone, once per process: a walk asks
    for its parameters and for its summary): 'permitted' or why not."""
    try:
        before = os.sched_getscheduler(0), os.sched_getparam(0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
        os.sched_setscheduler(0, before[0], before[1])
        return "permitted"
    except (OSError, AttributeError) as exc:
        return f"refused ({exc})"


# A real-time walk's default: the bridge on SCHED_FIFO 80, the control nodes 70, the recorder 1, where the OS
# permits it: rabbit bench's since 15 Dec. Before 22 Dec `rabbit walk --mode realtime` ran them all on normal
# scheduling unless told otherwise. `rabbit walk --mode realtime --start orbit --duration 20 --container
# processes --rt-priority P`, P = 0 / 80 alternated twice (22 Dec, load 1.2-1.8): 33.3 / 0.21 % and
# 48.2 / 0.42 % of deadlines missed, latency p99 4.08 / 0.98 and 4.60 / 0.99 ms.
DEFAULT_RT_PRIORITY = 80


def walk_rt_priority(opt: "WalkOptions") -> Tuple[int, str]:
    """(the bridge's SCHED_FIFO priority for this walk, why): lockstep -> 0 (normal scheduling, always); real
    time -> ``opt.rt_priority``, or DEFAULT_RT_PRIORITY when it is None, and 0 where the OS refuses SCHED_FIFO."""
    if opt.mode != "realtime":
        return 0, "lockstep: normal scheduling"
    wanted = DEFAULT_RT_PRIORITY if opt.rt_priority is None else int(opt.rt_priority)
    if wanted <= 0:
        return 0, "normal scheduling (asked for)"
    permitted = realtime_scheduling_permitted()
    if permitted != "permitted":
        return 0, f"SCHED_FIFO {permitted}: normal scheduling"
    return wanted, (f"SCHED_FIFO: the bridge {wanted}, control nodes {max(1, wanted - 10)}"
                    + (f", recorder {RECORDER_RT_PRIORITY}" if opt.record else ""))


@dataclass
class WalkOptions:
    steps: int = 100
    duration_s: float = 0.0               # sim time limit [s]; 0 = none (steps decide)
    mode: str = "lockstep"                # lockstep | realtime
    container: str = "processes"          # processes | composed
    gait: str = "walk_0p75"
    law: str = "pd"
    scenario: Scenario = field(default_factory=Scenario)   # start, push, walk time, gait switches
    record: Optional[str] = None          # MCAP path
    summary: Optional[str] = None         # JSON path
    settle_steps: int = 10
    timeout_s: float = 0.0                # wall-clock limit [s]; 0 = derived from steps
    degraded_miss_ratio: float = 0.01     # real time: more deadline misses than this = a degraded run
    view: Optional[int] = None            # serve the graph to Foxglove on this port (live_view)
    stall_timeout_s: float = 0.0          # no new sample for this long [s, wall] = a stall; 0 = 20 s lockstep, 3 s real time
    log_dir: Optional[str] = None
    torso_offset_rad: float = 0.0
    # Parameters of any node, applied in this order over the walk's own: a node-keyed ROS 2 params file,
    # then ``node_params`` ({node: {param: value}}), then ``sets`` ("NODE.PARAM=VALUE", as --set).
    params_file: Optional[str] = None
    node_params: Dict[str, Dict[str, object]] = field(default_factory=dict)
    sets: List[str] = field(default_factory=list)
    executor: str = "events"
    quiet: bool = False
    # every process (and the walk's own monitor) in this ROS namespace: the graph's topics, service and
    # clock under NS (/robot1/rabbit/..., /robot1/clock); two graphs in two namespaces share a domain
    namespace: str = "/"
    # real time: the bridge's SCHED_FIFO priority (control nodes 10 below, the recorder 1; walk_rt_priority);
    # None = DEFAULT_RT_PRIORITY where the OS permits it; 0 = normal scheduling. Lockstep: always normal.
    rt_priority: Optional[int] = None


def graph_parameters(opt: WalkOptions, gait_path: str, q0, v0, contact0, *,
                     monitor_window_cycles: int = 0) -> Dict[str, Dict[str, object]]:
    """Every node's parameters for this walk, node-keyed, checked against the nodes' specs.

    ``monitor_window_cycles``: lockstep, the bridge holds its loop for a walk monitor this many samples
    behind (the caller runs one that reports its progress: `rabbit walk`); 0 (default) = no monitor.

    Raises:
        ParameterError: an unknown node or parameter, or a value of the wrong type or out of
            range (one line naming it), before any process starts.
    """
    common = {"use_sim_time": True, "mode": opt.mode, "executor": opt.executor}
    sc = opt.scenario
    bridge = {"mode": opt.mode, "executor": opt.executor,
              "initial_q": [float(x) for x in q0], "initial_v": [float(x) for x in v0],
              "initial_contact": CONTACT_NAMES[tuple(bool(c) for c in contact0)],
              # the walk monitor (and the recorder) must see sample 0: rabbit walk gives the start signal
              "wait_for_start": True, "start_delay_s": 0.2,
              # lockstep + recording: the loop waits for the recorder rather than outrun it; lockstep with
              # a monitor: for the monitor too
              "recorder_window_cycles": 400 if (opt.record and opt.mode == "lockstep") else 0,
              "monitor_window_cycles": int(monitor_window_cycles) if opt.mode == "lockstep" else 0}
    poll_from, poll_until = bridge_command_poll(opt.container, opt.mode)
    if poll_until > 0.0:
        bridge.update(command_poll_from_s=poll_from, command_poll_s=poll_until)
    if sc.push is not None:
        t, (fx, fz), d = sc.push
        bridge.update(push_at_s=float(t), push_force_x_n=fx, push_force_z_n=fz, push_duration_s=d)
    params: Dict[str, Dict[str, object]] = {
        "sim_bridge": bridge,
        "encoder_driver": dict(common),
        "estimator": dict(common),
        "leg_commutation": {**common, "gait": gait_path, "start_walking_at_s": float(sc.walk_time_s)},
        "hzd_controller": {**common, "gait": gait_path, "law": opt.law, "torso_offset_rad": opt.torso_offset_rad},
    }
    if opt.record:
        params["recorder"] = {"use_sim_time": True, "mode": opt.mode}
    # the walk's priorities first: a params file, node_params and --set override them
    merge_parameters(params, priorities(walk_rt_priority(opt)[0], record=bool(opt.record)))
    if opt.params_file:
        merge_parameters(params, read_params_file(opt.params_file))
    merge_parameters(params, opt.node_params)
    merge_parameters(params, parse_sets(opt.sets))
    specs = graph_specs()
    check_node_parameters(specs, params)
    # values as the nodes will read them (ints given for floats become floats: the file is typed)
    return {node: _as_declared(specs[node], values) for node, values in params.items()}


def _as_declared(spec, values: Dict[str, object]) -> Dict[str, object]:
    """One node's values coerced to their declared kinds (names it does not declare, e.g. rclpy's, as given)."""
    by_name = {fs.name: fs for fs in spec.fields()}
    out = {}
    for name, value in values.items():
        fs = by_name.get(name)
        if fs is not None:
            value = fs.coerce(value, f"node '{spec.node}'")
            value = list(value) if isinstance(value, tuple) else value
            if value is None:
                # A params file cannot carry "no value" (rcl reads null as the string 'null'): an unset
                # parameter is one the file leaves out, which gives its default -- so only unset ones.
                if fs.default is not None:
                    raise ParameterError(f"node '{spec.node}': parameter '{name}' cannot be unset (its default is "
                                         f"{fs.default!r}; only a parameter unset by default can be)")
                continue
        out[name] = value
    return out


def merge_parameters(into: Dict[str, Dict[str, object]], extra: Dict[str, Dict[str, object]]) -> None:
    for node, values in extra.items():
        into.setdefault(node, {}).update(values)


def parse_sets(sets: Sequence[str]) -> Dict[str, Dict[str, object]]:
    """``NODE.PARAM=VALUE`` items (VALUE in YAML, as ``-p``) -> {node: {param: value}}.

    Raises:
        ParameterError: an item not of that form, naming it.
    """
    import yaml
    out: Dict[str, Dict[str, object]] = {}
    for item in sets:
        key, eq, text = item.partition("=")
        node, dot, name = key.partition(".")
        if not (eq and dot and node and name):
            raise ParameterError(f"--set {item!r}: expected NODE.PARAM=VALUE (e.g. sim_bridge.plant_torso_extra_mass_kg=10)")
        try:
            value = yaml.safe_load(text) if text.strip() else ""
        except yaml.YAMLError as exc:
            raise ParameterError(f"--set {item!r}: the value is not valid YAML ({str(exc).splitlines()[0]})") from None
        out.setdefault(node.strip(), {})[name.strip()] = value
    return out


def read_params_file(path) -> Dict[str, Dict[str, object]]:
    """A node-keyed ROS 2 parameters file (``node: {ros__parameters: {...}}``) -> {node: {param: value}}.

    Raises:
        ParameterError: missing file, YAML error (file and line), or not that layout.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ParameterError(f"params file {p}: cannot be read ({exc.strerror})") from None
    return parse_params_text(text, f"params file {p}")


def parse_params_text(text: str, where: str) -> Dict[str, Dict[str, object]]:
    """The text of a node-keyed ROS 2 parameters file -> {node: {param: value}} (what
    ``params_file_text`` writes; ``read_params_file`` and a recording's params record read it).

    Raises:
        ParameterError: YAML error (``where`` and line), or not that layout.
    """
    import yaml
    try:
        doc = yaml.safe_load(text) or {}
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f":{mark.line + 1}" if mark is not None else ""
        raise ParameterError(f"{where}{at}: not valid YAML ({getattr(exc, 'problem', None) or exc})") from None
    if not isinstance(doc, dict):
        raise ParameterError(f"{where}: expected a mapping of node names to {{ros__parameters: ...}}")
    out: Dict[str, Dict[str, object]] = {}
    for node, section in doc.items():
        key = str(node).rsplit("/", 1)[-1]   # a node name; a namespaced key (/robot1/sim_bridge) by its node
        if not isinstance(section, dict) or not isinstance(section.get("ros__parameters", {}), dict) \
                or set(section) - {"ros__parameters"}:
            raise ParameterError(f"{where}: node '{node}' must hold one 'ros__parameters' mapping")
        out[key] = dict(section.get("ros__parameters") or {})
    return out


def params_file_text(params: Dict[str, Dict[str, object]], namespace: str = "/") -> str:
    """The node-keyed ROS 2 parameters file of ``params`` (what every process is started from). In a
    namespace other than "/" the keys are the nodes' fully qualified names (/robot1/sim_bridge: rcl
    matches a bare name to the node in "/" only)."""
    import yaml
    prefix = "" if namespace in ("", "/") else namespace.rstrip("/") + "/"
    doc = {prefix + node: {"ros__parameters": dict(sorted(values.items()))} for node, values in params.items()}
    return ("# every node's parameters for this run (ROS 2 --params-file format)\n"
            + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=120))


def write_params_file(path: Path, params: Dict[str, Dict[str, object]], namespace: str = "/") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(params_file_text(params, namespace), encoding="utf-8")
    return path


def start_graph(group: ProcessGroup, opt: WalkOptions, params: Dict[str, Dict[str, object]]) -> None:
    group.log_dir.mkdir(parents=True, exist_ok=True)
    (group.log_dir / BRIDGE_FINAL).unlink(missing_ok=True)   # a log dir used before: not that run's counters
    params = dict(params)
    params["sim_bridge"] = dict(params["sim_bridge"],
                                final_status_file=str((group.log_dir / BRIDGE_FINAL).resolve()))
    params_path = (group.log_dir / "params.yaml").resolve()
    if opt.record:
        meta_file = (group.log_dir / "recording_metadata.json").resolve()
        meta_file.write_text(json.dumps({GRAPH_METADATA: {
            "mode": opt.mode, "container": opt.container, "gait": opt.gait, "law": opt.law,
            "scenario": json.dumps(asdict(opt.scenario), sort_keys=True)}}, indent=1) + "\n")
        params["recorder"] = dict(params.get("recorder", {}), output=str(Path(opt.record).resolve()),
                                  metadata_file=str(meta_file), params_file=str(params_path),
                                  counts_file=str((group.log_dir / "recorder_counts.json").resolve()))
        for n in CONTROL_NODES:   # what each published: the reference of the recording's losses (summary)
            out = group.log_dir / PUBLISHED.format(node=n)
            out.unlink(missing_ok=True)
            params[n] = dict(params.get(n, {}), publication_counts_file=str(out.resolve()))
    ns = opt.namespace
    write_params_file(params_path, params, ns)
    group.start("sim_bridge", "rabbit_sim_bridge", "sim_bridge",
                ros_args("sim_bridge", params_file=params_path, namespace=ns))
    start_control_nodes(group, opt.container, params_path, namespace=ns)
    if opt.view is not None:   # normal priority, best effort, at the display rate: off the control path
        group.start("live_view", "rabbit_control", "live_view",
                    ros_args(None, {"port": int(opt.view)}, namespace=ns))
    if opt.record:
        group.start("recorder", "rabbit_control", "recorder", ros_args("recorder", params_file=params_path, namespace=ns),
                    grace_s=130.0)  # it drains its queues before completing the file


def start_control_nodes(group: ProcessGroup, container: str, params_file: Path, namespace: str = "/") -> None:
    """The four control nodes from one params file: one process each (``processes``) or one
    control_container (``composed``: each node picks its own section of the file), in ``namespace``."""
    if container == "processes":
        for n in CONTROL_NODES:
            group.start(n, "rabbit_control", n, ros_args(n, params_file=params_file, namespace=namespace))
    elif container == "composed":
        group.start("control_container", "rabbit_control", "control_container",
                    ros_args(None, params_file=params_file, namespace=namespace))
    else:
        raise RabbitError(f"--container must be 'processes' or 'composed', got {container!r}")


def walk_parameters(opt: WalkOptions):
    """The gait, the model and every node's parameters of this walk: ``(gait, rabbit, params)`` (in
    lockstep the bridge holds its loop for the walk's monitor: MONITOR_WINDOW_CYCLES)."""
    if opt.mode not in ("lockstep", "realtime"):
        raise RabbitError(f"--mode must be 'lockstep' or 'realtime', got {opt.mode!r}")
    params_file = load_parameters()
    resolved = library_gait_path(opt.gait)
    gait = load_gait(resolved, expected_fingerprint=params_file.fingerprint())
    # a shipped gait goes to the nodes by name (a recording then verifies on any checkout); a file by its path
    gait_path = opt.gait if resolved.parent == gait_library_dir() and resolved.stem == opt.gait else str(resolved)
    rabbit = RabbitModel(params_file)
    q0, v0, contact0 = initial_state(gait, opt.scenario.start, rabbit)
    return gait, rabbit, graph_parameters(opt, gait_path, q0, v0, contact0,
                                          monitor_window_cycles=MONITOR_WINDOW_CYCLES)


def write_hand_start_params(opt: WalkOptions, path: Path) -> Path:
    """The params file of this walk for a graph started by hand (README, "Running the nodes"):
    the same pose, walk start and push, in sim time, as `rabbit walk` gives its processes; only
    the bridge does not wait for a start signal, nor for a monitor's progress, since no `rabbit walk`
    monitor is there (in lockstep it re-publishes sample 0 until the control nodes answer, so the
    order in which they are started does not matter). With a namespace the keys are the nodes' full names, for
    processes started with ``-r __ns:=NS``."""
    opt = with_namespace(opt)
    _, _, params = walk_parameters(opt)
    params["sim_bridge"] = dict(params["sim_bridge"], wait_for_start=False, start_delay_s=0.0,
                                monitor_window_cycles=0)
    return write_params_file(path, params, opt.namespace)


def with_namespace(opt: WalkOptions) -> WalkOptions:
    """``opt`` with its namespace checked and normalised (absolute, no trailing '/': '' and '/' are "/").

    Raises:
        RabbitError: not a valid ROS namespace (one line naming it).
    """
    try:
        return replace(opt, namespace=topics.namespace_of(opt.namespace))
    except ValueError as exc:
        raise RabbitError(f"--namespace: {exc}") from None


def run_walk(opt: WalkOptions) -> dict:
    """Run one walk; returns the summary (and writes it to ``opt.summary``)."""
    opt = with_namespace(opt)
    gait, rabbit, params = walk_parameters(opt)
    log_dir = Path(opt.log_dir or Path("out") / "logs" / time.strftime("walk-%Y%m%d-%H%M%S"))
    # lockstep runs as fast as the machine allows: allow for a loaded machine (~5 s of wall time a step)
    timeout = opt.timeout_s or (60.0 + opt.steps * (5.0 if opt.mode == "lockstep" else 0.8))
    if opt.duration_s:
        timeout = max(timeout, 60.0 + 3 * opt.duration_s)
    import signal
    # SIGTERM/SIGHUP end the run like Ctrl-C: the process group is stopped on the way out (no orphans).
    def _interrupt(signum, _frame):
        raise KeyboardInterrupt(f"signal {signum}")
    previous = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        return _run_walk(opt, gait, rabbit, params, log_dir, timeout)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _run_walk(opt: WalkOptions, gait, rabbit: RabbitModel, params, log_dir: Path, timeout: float) -> dict:
    with allocate_domain_id(honour_environment=True) as domain:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        env = local_graph_environment(env)
        saved = os.environ.get("ROS_DOMAIN_ID")
        os.environ["ROS_DOMAIN_ID"] = str(domain)  # for this process's own (monitor) node
        try:
            return _run_in_domain(opt, gait, rabbit, params, log_dir, timeout, domain, env)
        finally:
            if saved is None:
                os.environ.pop("ROS_DOMAIN_ID", None)
            else:
                os.environ["ROS_DOMAIN_ID"] = saved


def _run_in_domain(opt: WalkOptions, gait, rabbit: RabbitModel, params, log_dir: Path, timeout: float,
                   domain: int, env: Dict[str, str]) -> dict:
    with ProcessGroup(log_dir, env=env) as group:
        t_wall0 = time.monotonic()
        summary = _watch(opt, gait, rabbit, group, timeout, t_wall0, start=lambda: start_graph(group, opt, params),
                         monitor_window=int(params["sim_bridge"].get("monitor_window_cycles", 0)))
        summary["wall_time_s"] = time.monotonic() - t_wall0
        codes = group.stop(first=("sim_bridge",))
    try:
        summary["bridge_final"] = json.loads((log_dir / BRIDGE_FINAL).read_text())
    except (OSError, ValueError):
        summary["bridge_final"] = None
    if opt.mode == "realtime" and summary["bridge_final"]:
        summary.update(realtime_figures(summary["bridge_final"]))
        summary.update(degradation(summary, opt.degraded_miss_ratio))
    rt_priority, scheduling = walk_rt_priority(opt)
    summary["scheduling"] = {"rt_priority": rt_priority, "how": scheduling,
                             "priorities": {n: int(p.get("realtime_priority", 0)) for n, p in params.items()
                                            if n in ("sim_bridge", "recorder", *CONTROL_NODES)}}
    summary.update({"mode": opt.mode, "container": opt.container, "gait": gait.name, "law": opt.law,
                    "start": opt.scenario.start, "ros_domain_id": domain, "log_dir": str(log_dir),
                    **({"namespace": opt.namespace} if opt.namespace != "/" else {}),
                    "design_speed_mps": float(gait.figures.get("speed_mps", float("nan"))),
                    "design_step_length_m": float(gait.figures.get("step_length_m", float("nan"))),
                    "exit_codes": codes})
    if opt.record:
        summary["record"] = str(opt.record)
        summary.update(_recorder_counts(log_dir))
        if summary.get("recording") and summary.get("bridge_final"):
            final = summary["bridge_final"]
            published = {**_bridge_publication_counts(final, opt.namespace),
                         **_publication_counts(log_dir, opt.namespace)}
            summary["recording"].update(recording_losses(summary["recording"]["recorded"],
                                                         final["samples_published"], published))
    if opt.summary:
        Path(opt.summary).parent.mkdir(parents=True, exist_ok=True)
        Path(opt.summary).write_text(json.dumps(summary, indent=2, default=float) + "\n")
    return summary



def realtime_figures(final: dict) -> dict:
    """Deadline misses and latency of a real-time run, from the bridge's final counters (the whole
    run; its periodic /rabbit/sim/status can be up to a second old). A miss is a tick whose command
    had not arrived; latency is command reception minus sample publication, on the bridge's clock."""
    ticks = int(final.get("realtime_ticks") or 0)
    return {"realtime_ticks": ticks,
            "deadline_miss_ratio": int(final["commands_missing"]) / ticks if ticks else float("nan"),
            "latency_p50_ms": final["latency_p50_ms"], "latency_p99_ms": final["latency_p99_ms"],
            "latency_max_ms": final["latency_max_ms"], "latency_samples": final["latency_samples"]}


def degradation(summary: dict, threshold: float) -> dict:
    """Real time: a run whose deadline misses exceed ``threshold`` is degraded, and the figures that
    depend on the control loop's timing (speed, step length, tracking) are marked as taken under it."""
    ratio = summary.get("deadline_miss_ratio")
    if ratio is None or not ratio == ratio or ratio <= threshold:
        return {"degraded": False}
    return {"degraded": True,
            "degraded_reason": f"{ratio:.1%} of the deadlines missed (threshold {threshold:.1%}): the commands were held "
                               "or the watchdog applied while the graph was late",
            "degraded_figures": ["mean_speed_mps", "mean_step_length_m", "tracking_rms_rad", "theta_dot_minus"]}


def _publication_counts(log_dir: Path, namespace: str = "/") -> Dict[str, int]:
    """What the control nodes published on each topic, by the name recordings give it (the default
    namespace's), from the files they wrote at exit; a node that left none (killed) is missing."""
    out: Dict[str, int] = {}
    for n in CONTROL_NODES:
        try:
            got = json.loads((log_dir / PUBLISHED.format(node=n)).read_text())["published"]
        except (OSError, ValueError, KeyError, TypeError):
            continue
        for wire, count in got.items():
            out[topics.unresolve(wire, namespace)] = int(count)
    return out


def _bridge_publication_counts(final: dict, namespace: str = "/") -> Dict[str, int]:
    """What the bridge handed to the middleware on each topic it publishes a sample on (its final
    counters' ``published``), by the name recordings give it; empty when its counters have none."""
    got = final.get("published")
    if not isinstance(got, dict):
        return {}
    return {topics.unresolve(wire, namespace): int(count) for wire, count in got.items()}


def recording_losses(recorded: Dict[str, int], samples_published: int, published: Dict[str, int]) -> dict:
    """A recording's losses per per-cycle topic, each against what was published on it.

    Every topic whose publisher counted its messages (``published``): against that count, exact -- a
    control node's (it writes its count at exit; in real time a node may skip a sample -- best effort,
    depth 1 -- and nothing is published that the recorder could have lost) and the bridge's (its final
    counters: re-publications of a waiting sample included, and a sample a SIGTERM cut short between
    its topics counted on each topic it reached). A topic whose node left no count (killed): against
    the bridge's ``samples_published``; a shortfall of one is then the last sample's answers in flight
    when the bridge stopped, and is not counted.
    """
    lost, reference = {}, {}
    for t, c in recorded.items():
        if topics.local(t) not in topics.PER_CYCLE:
            continue
        if t in published:
            short, reference[t] = published[t] - c, "published by its node"   # the bridge too: its own count
            if short > 0:
                lost[t] = short
        else:
            short, reference[t] = samples_published - c, "samples the bridge published"
            if short > 1:
                lost[t] = short
    return {"published_per_cycle_topic": samples_published,
            "published": {t: published.get(t, samples_published) for t in reference},
            "lost_reference": reference, "lost": lost}


def _recorder_counts(log_dir: Path) -> dict:
    p = log_dir / "recorder_counts.json"
    try:
        return {"recording": json.loads(p.read_text())}
    except (OSError, ValueError):
        return {"recording": None}


def signal_start_when_connected(node, executor, group: ProcessGroup, opt: WalkOptions, watched, *,
                                 timeout_s: float = 60.0, read: Sequence[str] = ()) -> None:
    """Wait until the control path is connected, every topic we watch has its publisher, every topic
    of ``read`` (we publish it) its subscriber and, when recording, the recorder says it is ready;
    then tell the bridge to start (sample 0)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Empty, String
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pub = node.create_publisher(Empty, topics.SIM_START, latched)
    recorder_ready = {"ok": not opt.record}
    node.create_subscription(String, topics.RECORDER_READY, lambda m: recorder_ready.update(ok=True), latched)
    control_path = [topics.HW_SENSORS, topics.JOINT_STATES, topics.CONTACTS, topics.STATE, topics.PHASE,
                    topics.HW_COMMAND]
    if getattr(opt, "container", "processes") == "composed":
        # between the composed nodes these go in-process (nodes/container.py): no middleware subscriber
        control_path = [topics.HW_SENSORS, topics.HW_COMMAND]
        watched = [*watched, topics.JOINT_STATES, topics.CONTACTS, topics.STATE, topics.PHASE]
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
        group.check_alive()
        ok = recorder_ready["ok"] and all(node.count_publishers(t) >= 1 for t in watched) \
            and all(node.count_subscribers(t) >= 1 for t in read)
        ok = ok and all(node.count_publishers(t) >= 1 and node.count_subscribers(t) >= 1 for t in control_path)
        if ok:
            t_settle = time.monotonic() + 0.3   # discovery seen; let the endpoints match
            while time.monotonic() < t_settle:
                executor.spin_once(timeout_sec=0.05)
            pub.publish(Empty())
            return
    raise LaunchError(f"the graph did not connect within {timeout_s:.0f} s; see the logs in {group.log_dir}")


def _bridge_stall(status) -> str:
    """What the bridge says it waits for (its latest status), if anything."""
    if not status:
        return ""
    st = status[-1]
    why = getattr(st, "stall_reason", "") or ""
    return f"; the bridge: {why}" if why else f"; the bridge's last status: cycle {st.cycle}"


def _watch(opt: WalkOptions, gait, rabbit: RabbitModel, group: ProcessGroup, timeout: float, t_wall0: float,
           start, monitor_window: int = 0) -> dict:
    """Subscribe first, then ``start()`` the graph (the bridge waits for this monitor), then watch.

    ``monitor_window``: the bridge's monitor_window_cycles (lockstep: report progress; 0 = not waited for).
    Its per-cycle streams are reliable in lockstep, unlike the control nodes' (rabbit_runtime.qos): nothing
    re-sends an observer's lost sample, and on best effort a monitor stopped 5 s lost samples
    (tests/test_monitor_flow_control.py, the CI run of 36a7e56; likely Fast DDS's 1 s shared-memory health
    check, read in its source, docs/PERFORMANCE.md "Best effort readers in lockstep")."""
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rabbit_msgs.msg import BridgeStatus, GaitPhase, HzdStatus, MotorCommand
    from rabbit_msgs.srv import SwitchGait
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Empty, UInt64

    from rabbit_runtime.cycles import CycleClock
    from rabbit_runtime.qos import command_qos

    cycle_of_ns = CycleClock.from_parameters(rabbit.params).cycle_of_ns
    monitor = WalkMonitor(rabbit, settle_steps=opt.settle_steps, period_s=rabbit.params.sample_period_s,
                          end_steps=opt.steps, end_time_s=opt.duration_s)
    truth: Dict[int, tuple] = {}
    status: List[BridgeStatus] = []
    latest = {"phase_cycle": -1, "first_phase_cycle": -1, "commands": 0, "phases": 0, "truths": 0, "phase_gaps": 0,
              "progress_at": 0.0}
    reliable = opt.mode == "lockstep"
    qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    # in the graph's namespace: the relative topic and service names below resolve to the graph's
    node = rclpy.create_node("rabbit_walk", namespace=opt.namespace, context=ctx)
    # Phases must be seen in order with their truth: keep a short history of truth by cycle.
    pending_phases: List[GaitPhase] = []
    # Flow control (lockstep): the newest cycle consumed of each stream the summary is made of; a
    # sample is consumed when all four are. Reported every topics.PROGRESS_EVERY samples until the walk is
    # over (then frozen: the bridge goes at most monitor_window past the last report).
    seen = {"truth": -1, "phase": -1, "status": -1, "command": -1}
    progress = {"reported": 0, "reports": 0, "frozen": False}
    progress_pub = node.create_publisher(UInt64, topics.MONITOR_PROGRESS, 10) if reliable and monitor_window > 0 else None
    progress_msg = UInt64()
    # the end of a lockstep walk: the bridge told to stop; the recorder's progress (samples written on
    # every per-cycle topic)
    stop_pub = node.create_publisher(Empty, topics.SIM_STOP, command_qos()) if reliable else None
    recorder = {"written": 0}
    if reliable and opt.record:
        node.create_subscription(UInt64, topics.RECORDER_PROGRESS,
                                 lambda m: recorder.update(written=max(recorder["written"], int(m.data))), 10)

    def report_progress(again: bool = False) -> None:
        """The samples consumed to the bridge: every topics.PROGRESS_EVERY, or ``again`` (a report lost or
        sent before the bridge matched must not hold the loop for ever)."""
        if progress_pub is None or progress["frozen"]:
            return
        n = min(seen.values()) + 1
        if n >= progress["reported"] + topics.PROGRESS_EVERY or (again and n > 0):
            progress_msg.data = n
            progress_pub.publish(progress_msg)
            progress["reported"] = n
            progress["reports"] += 1

    # The four per-cycle streams arrive as codec records (rabbit_runtime.lean), taken by the monitor's
    # loop (MonitorTakes), not dispatched by its executor: 2-3 us a message instead of ~120 us for the
    # SingleThreadedExecutor's dispatch plus a deserialisation into message objects -- a starved
    # real-time monitor fell behind the walk (it counted too few steps, and judged the duration on a
    # phase cycle seconds old while the bridge ticked on).
    def on_truth(m) -> None:
        k = cycle_of_ns(m.header_stamp_sec * 1_000_000_000 + m.header_stamp_nanosec)
        latest["truths"] += 1
        truth[k] = (np.array(m.position), np.array(m.velocity))
        monitor.on_cycle(k)
        monitor.on_truth(k, truth[k][0])
        seen["truth"] = max(seen["truth"], k)
        drain()
        report_progress()

    def drain() -> None:
        # A phase waits for the truth of the sample before it (the pre-impact state); if that
        # truth was missed (the monitor joined late), a later truth releases it without one.
        newest = max(truth) if truth else -1
        while pending_phases and (pending_phases[0].cycle - 1 in truth or pending_phases[0].cycle == 0
                                  or newest >= pending_phases[0].cycle):
            ph = pending_phases.pop(0)
            monitor.on_phase(int(ph.cycle), ph.phase, ph.previous_phase, ph.transition, ph.step, ph.reason,
                             truth_before=truth.get(ph.cycle - 1))
            monitor.on_cycle(int(ph.cycle))
            seen["phase"] = max(seen["phase"], int(ph.cycle))
            for old in [c for c in truth if c < ph.cycle - 50]:
                del truth[old]

    def on_phase(m) -> None:
        if m.cycle <= latest["phase_cycle"]:
            return
        if latest["phase_cycle"] >= 0 and m.cycle != latest["phase_cycle"] + 1:
            latest["phase_gaps"] += 1
        latest["phase_cycle"] = m.cycle
        if latest["first_phase_cycle"] < 0:
            latest["first_phase_cycle"] = m.cycle
        latest["phases"] += 1
        latest["progress_at"] = time.monotonic()
        pending_phases.append(m)
        drain()
        report_progress()

    def on_status(m) -> None:
        monitor.on_status(m.cycle, np.array(m.y), m.mode == MotorCommand.MODE_WALK)
        seen["status"] = max(seen["status"], int(m.cycle))
        report_progress()

    def on_command(m) -> None:
        latest["commands"] += 1
        monitor.on_command(np.array(m.effort), int(m.cycle))
        seen["command"] = max(seen["command"], int(m.cycle))
        report_progress()

    takes = MonitorTakes(rclpy.create_node("_rabbit_walk_takes", namespace=opt.namespace, context=ctx,
                                           start_parameter_services=False, enable_rosout=False))
    for msg_type, topic, callback in ((JointState, topics.SIM_JOINT_STATES, on_truth), (GaitPhase, topics.PHASE, on_phase),
                                      (HzdStatus, topics.HZD_STATUS, on_status), (MotorCommand, topics.HW_COMMAND, on_command)):
        takes.add(msg_type, topic, callback, qos)
    node.create_subscription(BridgeStatus, topics.SIM_STATUS, status.append,
                             QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    switch = node.create_client(SwitchGait, topics.SWITCH_GAIT)
    schedule = sorted(opt.scenario.gait_schedule)
    switches: List[dict] = []
    executor = takes.serving(rclpy.executors.SingleThreadedExecutor(context=ctx))
    executor.add_node(node)
    period = rabbit.params.sample_period_s
    start()
    signal_start_when_connected(node, executor, group, opt, [topics.SIM_JOINT_STATES, topics.PHASE,
                                                             topics.HZD_STATUS, topics.HW_COMMAND],
                                read=[t for t, pub in ((topics.MONITOR_PROGRESS, progress_pub), (topics.SIM_STOP, stop_pub))
                                      if pub is not None])
    from rabbit_control.progress import ProgressLine
    if opt.duration_s:
        progress_line = ProgressLine("walk", opt.duration_s, "s sim", quiet=opt.quiet)
    else:
        progress_line = ProgressLine("walk", opt.steps, "steps", quiet=opt.quiet)
    end_reason = "timeout"
    stall_s = opt.stall_timeout_s or (20.0 if opt.mode == "lockstep" else 3.0)
    latest["progress_at"] = time.monotonic()
    stall = ""
    end: Dict[str, object] = {}
    cpu = CpuWindow(group)
    try:
        last_check = 0.0
        while True:
            executor.spin_once(timeout_sec=0.05)
            cpu.walking(latest)
            now = time.monotonic()
            if now - last_check > 0.5:
                last_check = now
                group.check_alive()
                report_progress(again=True)
                if latest["phase_cycle"] > 0:
                    sim_s = latest["phase_cycle"] * period
                    if opt.duration_s:
                        progress_line.update(round(sim_s, 1), f"{monitor.steps} steps")
                    else:
                        progress_line.update(monitor.steps, f"sim {sim_s:.1f} s")
            if schedule and monitor.steps >= schedule[0][0]:
                step_at, name = schedule.pop(0)
                fut = switch.call_async(SwitchGait.Request(gait=name))
                executor.spin_until_future_complete(fut, timeout_sec=10.0)
                res = fut.result()
                switches.append({"after_step": monitor.steps, "gait": name,
                                 "accepted": bool(res and res.accepted), "message": res.message if res else "no answer"})
            if monitor.end_reason:   # the Nth step's impact, the duration, a fall: at monitor.end_cycle
                end_reason = monitor.end_reason
                break
            if now - latest["progress_at"] > stall_s:
                end_reason = "stalled"
                stall = (f"no new {node.resolve_topic_name(topics.PHASE)} from the control graph for {stall_s:.0f} s of wall "
                         f"time (last phase cycle {latest['phase_cycle']})" + _bridge_stall(status))
                break
            if now - t_wall0 > timeout:
                break
        cpu.decided(latest)   # before anything is stopped
        if reliable and end_reason in ("fell", "steps", "duration"):
            end = _stop_and_consume(group, executor, latest, seen, progress, stop_pub, recorder if opt.record else None,
                                    stall_s)
        elif end_reason in ("fell", "steps", "duration"):
            end = _stop_realtime(group, executor, latest, seen, stall_s)
        # let the latest bridge status arrive (stopped: and the answers still in flight)
        t_end = time.monotonic() + 0.3
        while time.monotonic() < t_end:
            executor.spin_once(timeout_sec=0.05)
    finally:
        progress_line.close()
        executor.shutdown()
        takes.node.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    s = monitor.summary()
    s["end_reason"] = end_reason
    if stall:
        s["stall"] = stall
    if monitor.end_cycle is not None:
        # the walk's end (the Nth step's impact, ...): the figures stop there; what the bridge published past
        # it (what a recording holds past it) is counted apart
        last = end.get("monitor", {}).get("bridge_last_sample")
        s["end_cycle"] = monitor.end_cycle
        s["cycles_after_end"] = (s["cycles"] - 1 if last is None else last) - monitor.end_cycle
        s["steps_after_end"] = len(monitor.impact_cycles_after_end)
    s["monitor"] = {"phase_messages": latest["phases"], "truth_messages": latest["truths"],
                    "phase_gaps": latest["phase_gaps"], "command_messages": latest["commands"],
                    "window_cycles": monitor_window if progress_pub is not None else 0,
                    "progress_reports": progress["reports"], **end.get("monitor", {})}
    s.update(cpu.summary())
    s["gait_switches"] = switches
    if status:
        st = status[-1]
        s["bridge"] = {"cycles": int(st.cycle), "commands_applied": int(st.commands_applied),
                       "commands_rejected": int(st.commands_rejected), "commands_late": int(st.commands_late),
                       "commands_missing": int(st.commands_missing), "efforts_saturated": int(st.efforts_saturated),
                       "sensor_republishes": int(st.sensor_republishes), "step_time_p99_us": st.step_time_p99_us}
    return s


class CpuWindow:
    """CPU per cycle of every process of a walk's ProcessGroup and of the walk monitor (this process,
    MONITOR_PROCESS) over its walking window (processes.group_cpu_seconds: user + system time of every
    thread). A first snapshot once the monitor has seen a phase cycle CPU_WARMUP_CYCLES past its first
    phase (``walking``, called on every turn of the monitor's loop), the last when the walk is decided
    over (steps, duration, a fall; a stall or the wall-clock limit too), before anything is stopped
    (``decided``); divided by the phase cycles the monitor saw between the two. A monitor starved by the
    real-time processes can take the end of the warm-up and the walk's end in one turn: the window then
    starts at the snapshot of the turn it saw its first phase in (warm-up included) -- not when the walk
    ended within the warm-up.

    ``summary()``: ``cpu_us_per_cycle`` ({process name: us per cycle}: the bridge, each control process,
    the recorder when recording, the monitor), ``cpu_window_cycles`` (the cycles divided by) and
    ``cpu_window_s`` (the wall time between the snapshots); a walk that ended within the warm-up (or
    before the monitor saw a phase) gives {}, 0 and 0."""

    def __init__(self, group: ProcessGroup, warmup_cycles: int = CPU_WARMUP_CYCLES):
        self.group, self.warmup_cycles = group, warmup_cycles
        # each (phase cycle, monotonic time, CPU seconds by name): at the first phase seen, past the
        # warm-up, at the decision
        self.first: Optional[tuple] = None
        self.start: Optional[tuple] = None
        self.end: Optional[tuple] = None

    def _snapshot(self, latest: dict) -> tuple:
        return int(latest["phase_cycle"]), time.monotonic(), group_cpu_seconds(self.group, MONITOR_PROCESS)

    def _warm(self, latest: dict) -> bool:
        first = latest["first_phase_cycle"]
        return first >= 0 and latest["phase_cycle"] >= first + self.warmup_cycles

    def walking(self, latest: dict) -> None:
        if self.first is None and latest["first_phase_cycle"] >= 0:
            self.first = self._snapshot(latest)
        if self.start is None and self._warm(latest):
            self.start = self._snapshot(latest)

    def decided(self, latest: dict) -> None:
        if self.end is None and self._warm(latest):
            self.end = self._snapshot(latest)

    def summary(self) -> dict:
        if self.end is not None:
            for start in (self.start, self.first):
                if start is not None and self.end[0] > start[0]:
                    cycles = self.end[0] - start[0]
                    return {"cpu_us_per_cycle": cpu_us_per_cycle(start[2], self.end[2], cycles),
                            "cpu_window_cycles": cycles, "cpu_window_s": self.end[1] - start[1]}
        return {"cpu_us_per_cycle": {}, "cpu_window_cycles": 0, "cpu_window_s": 0.0}


class MonitorTakes:
    """The walk monitor's per-cycle streams, taken by its loop (rabbit_runtime.lean.RawTakes, as the
    recorder takes its topics) and decoded by the codec. ``serving(executor)`` wraps the monitor's
    executor so that every ``spin_once`` also takes what is waiting -- the monitor's loops (the start,
    the watch, the end of a lockstep walk) stay as they are -- and its waits are at most TAKE_PERIOD_S,
    since the takes wake nothing."""

    TAKE_PERIOD_S = 0.005

    def __init__(self, node):
        from rabbit_runtime.lean import RawTakes
        self.node = node
        self._raw = RawTakes(node)

    def add(self, msg_type, topic: str, callback, qos) -> None:
        from rabbit_runtime.lean import codec_of
        decode = codec_of(msg_type).decode
        self._raw.add(msg_type, topic, qos, lambda data, _info: callback(decode(data)))

    def take_all(self) -> int:
        return self._raw.take_all()

    def serving(self, executor) -> "_TakingExecutor":
        return _TakingExecutor(executor, self)


class _TakingExecutor:
    """An executor whose ``spin_once`` also takes the monitor's streams (MonitorTakes.serving)."""

    def __init__(self, executor, takes: MonitorTakes):
        self._executor = executor
        self._takes = takes

    def spin_once(self, timeout_sec=None) -> None:
        period = MonitorTakes.TAKE_PERIOD_S
        self._executor.spin_once(timeout_sec=period if timeout_sec is None else min(timeout_sec, period))
        self._takes.take_all()

    def spin_until_future_complete(self, future, timeout_sec=None) -> None:
        end = None if timeout_sec is None else time.monotonic() + timeout_sec
        while not future.done() and (end is None or time.monotonic() < end):
            self.spin_once(timeout_sec=MonitorTakes.TAKE_PERIOD_S)

    def __getattr__(self, name):
        return getattr(self._executor, name)


def _received(latest: dict) -> int:
    return latest["truths"] + latest["phases"] + latest["commands"]


def _spin_until_quiet(executor, latest: dict, quiet_s: float, limit_s: float = 10.0) -> None:
    """Serve the monitor's callbacks until nothing new has arrived for ``quiet_s`` [s, wall] (at most ``limit_s``)."""
    t0 = t_new = time.monotonic()
    mark = _received(latest)
    while time.monotonic() - t_new < quiet_s and time.monotonic() - t0 < limit_s:
        executor.spin_once(timeout_sec=0.05)
        if _received(latest) != mark:
            mark, t_new = _received(latest), time.monotonic()


def _stop_realtime(group: ProcessGroup, executor, latest: dict, seen: dict, stall_s: float) -> dict:
    """Real time, the walk decided over: the bridge stopped at once, then what it published consumed until
    the graph is quiet, so the summary says what a recording holds past the end (module docstring). Its
    samples are best effort: none is sent again, so nothing needs the bridge up once it has published
    them, and its loop ends within a tick of the SIGTERM. The newest phase received when the decision was
    taken, the bridge's last sample (its final counters, exact under a SIGTERM mid-publication), and how
    far the monitor consumed."""
    decision_cycle = int(latest["phase_cycle"])
    group.stop_now(["sim_bridge"])
    last = _bridge_last_sample(group)
    _spin_until_quiet(executor, latest, 0.5, limit_s=stall_s)
    consumed = min(seen["truth"], seen["phase"])
    return {"monitor": {"decision_cycle": decision_cycle, "bridge_last_sample": last,
                        "consumed_to": consumed, "consumed_all": last is not None and consumed >= last}}


def _bridge_last_sample(group: ProcessGroup) -> Optional[int]:
    """The newest sample the stopped bridge published (its final counters), None when it left none (killed)."""
    try:
        return int(json.loads((group.log_dir / BRIDGE_FINAL).read_text())["samples_published"]) - 1
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _stop_and_consume(group: ProcessGroup, executor, latest: dict, seen: dict, progress: dict, stop_pub,
                      recorder: Optional[dict], stall_s: float) -> dict:
    """Lockstep, the walk decided over: stop the loop and consume every sample the bridge published,
    so the summary counts what the recording holds (module docstring). ``recorder``: the recorder's
    progress (None: not recording). The newest phase received when the decision was taken, and how far
    the monitor consumed."""
    from std_msgs.msg import Empty
    progress["frozen"] = True      # the bridge publishes at most its window past the last report
    decision_cycle = int(latest["phase_cycle"])
    stop_pub.publish(Empty())      # ... and no further sample once this reaches it
    _spin_until_quiet(executor, latest, 0.5, limit_s=stall_s)
    recorder_caught_up = None
    if recorder is not None:
        # every sample the bridge published written on every per-cycle topic, while the writers are up
        # to repair what the middleware has not delivered yet (the recorder reports within 0.5 s)
        target = seen["truth"] + 1
        deadline = time.monotonic() + stall_s
        while recorder["written"] < target and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        recorder_caught_up = recorder["written"] >= target
    group.stop_now(["sim_bridge"])
    last = _bridge_last_sample(group)   # None: no final counters (killed): consume until the graph falls quiet
    if last is not None:
        mark, t_new = _received(latest), time.monotonic()
        while min(seen["truth"], seen["phase"]) < last and time.monotonic() - t_new < stall_s:
            executor.spin_once(timeout_sec=0.05)
            if _received(latest) != mark:
                mark, t_new = _received(latest), time.monotonic()
    else:
        _spin_until_quiet(executor, latest, 1.0)
    consumed = min(seen["truth"], seen["phase"])
    return {"monitor": {"decision_cycle": decision_cycle, "bridge_last_sample": last,
                        "consumed_to": consumed,
                        "consumed_all": last is not None and consumed >= last,
                        **({"recorder_caught_up": recorder_caught_up} if recorder is not None else {})}}
