"""`rabbit walk`: the bridge and every node as separate processes (through their `ros2 run`
executables), a push start, N steps, a summary -- and no orphans.

Sequence: allocate a ROS domain (or honour ROS_DOMAIN_ID); start sim_bridge, the four
control nodes (``processes``: one process each; ``composed``: one control_container
process) and, with ``record``, the recorder; wait until the graph answers (the bridge's
status shows commands applied); the robot stands in the gait's post-impact posture,
walking is enabled and the hip is pushed at scheduled sim times (so a lockstep run is
reproducible); watch steps, falls and speed on the truth and phase topics; stop every
process; write the summary.
"""
from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

from rabbit_runtime import topics
from rabbit_control.graph.domain import allocate_domain_id
from rabbit_control.graph.initial import initial_state
from rabbit_control.graph.monitor import WalkMonitor
from rabbit_control.graph.processes import LaunchError, ProcessGroup, param_text, ros_args
from rabbit_control.hzd.gait import load_gait, library_gait_path
from rabbit_description.errors import RabbitError
from rabbit_description.model import RabbitModel
from rabbit_description.parameters import load_parameters

CONTROL_NODES = ("encoder_driver", "estimator", "leg_commutation", "hzd_controller")


@dataclass
class WalkOptions:
    steps: int = 100
    duration_s: float = 0.0               # sim time limit [s]; 0 = none (steps decide)
    mode: str = "lockstep"                # lockstep | realtime
    container: str = "processes"          # processes | composed
    gait: str = "walk_0p75"
    law: str = "pd"
    start: str = "rest"                   # rest (push start) | orbit
    # Push start (seed: the controller active in the open stance, a push on the torso): walking enabled as
    # the push begins; 115 N for 0.25 s leaves the hip at 0.47 m/s, over the first step with no backward
    # step and converged (< 1 %) by step 6 on walk_0p75. The threshold is a hip speed of about 0.39 m/s
    # at the end of the push (105 N x 0.25 s walks, 100 N x 0.25 s rocks back first).
    walk_at_s: float = 0.3                # sim time walking is enabled [s]
    push_at_s: float = 0.3                # sim time of the push [s]
    push_force_n: float = 115.0           # forward hip push [N]
    push_duration_s: float = 0.25
    record: Optional[str] = None          # MCAP path
    summary: Optional[str] = None         # JSON path
    settle_steps: int = 10
    timeout_s: float = 0.0                # wall-clock limit [s]; 0 = derived from steps
    log_dir: Optional[str] = None
    gait_schedule: List[Tuple[int, str]] = field(default_factory=list)  # (step, gait): switch after that step
    torso_offset_rad: float = 0.0
    node_params: Dict[str, Dict[str, object]] = field(default_factory=dict)  # extra per-node parameters
    executor: str = "events"
    quiet: bool = False


def _node_parameters(opt: WalkOptions, gait_path: str, q0, v0, contact0) -> Dict[str, Dict[str, object]]:
    lock = opt.mode == "lockstep"
    common = {"use_sim_time": True, "reliable": lock, "executor": opt.executor}
    contact_name = {(True, True): "both", (True, False): "left", (False, True): "right", (False, False): "none"}
    params = {
        "sim_bridge": {"reliable": lock, "executor": opt.executor, "mode": opt.mode,
                       "initial_q": [float(x) for x in q0], "initial_v": [float(x) for x in v0],
                       "initial_contact": contact_name[tuple(contact0)],
                       "push_at_s": opt.push_at_s if opt.start == "rest" else -1.0,
                       "push_force_x_n": float(opt.push_force_n), "push_duration_s": float(opt.push_duration_s),
                       # the walk monitor (and the recorder) must see sample 0: rabbit walk gives the start signal
                       "wait_for_start": True, "start_delay_s": 0.2,
                       # lockstep + recording: the loop waits for the recorder rather than outrun it
                       "recorder_window_cycles": 400 if (opt.record and lock) else 0},
        # (final_status_file is set in start_graph, where the log directory is known)
        "encoder_driver": dict(common),
        "estimator": dict(common),
        "leg_commutation": {**common, "gait": gait_path,
                            "start_walking_at_s": opt.walk_at_s if opt.start == "rest" else 0.0},
        "hzd_controller": {**common, "gait": gait_path, "law": opt.law, "torso_offset_rad": opt.torso_offset_rad},
    }
    for node, extra in opt.node_params.items():
        params.setdefault(node, {}).update(extra)
    return params


def start_graph(group: ProcessGroup, opt: WalkOptions, params: Dict[str, Dict[str, object]]) -> None:
    bridge = dict(params["sim_bridge"], final_status_file=str((group.log_dir / "bridge_final.json").resolve()))
    group.log_dir.mkdir(parents=True, exist_ok=True)
    group.start("sim_bridge", "rabbit_sim_bridge", "sim_bridge", ros_args("sim_bridge", bridge))
    start_control_nodes(group, opt.container, params)
    if opt.record:
        meta_file = (group.log_dir / "recording_metadata.json").resolve()
        meta_file.write_text(json.dumps({GRAPH_METADATA: {
            "node_parameters": json.dumps(params, sort_keys=True), "mode": opt.mode, "container": opt.container,
            "gait": opt.gait, "law": opt.law, "start": opt.start}}, indent=1) + "\n")
        group.start("recorder", "rabbit_control", "recorder",
                    ros_args("recorder", {**params.get("recorder", {}),  # node_params["recorder"], if any
                                          "output": str(Path(opt.record).resolve()), "use_sim_time": True,
                                          "mode": opt.mode, "metadata_file": str(meta_file),
                                          "counts_file": str((group.log_dir / "recorder_counts.json").resolve())}),
                    grace_s=130.0)  # it drains its queues before completing the file


# The MCAP metadata record `rabbit walk --record` writes first: what `rabbit replay --verify` needs
# to start the control nodes as they were (node_parameters: JSON {node: {parameter: value}}).
GRAPH_METADATA = "rabbit_graph"


def start_control_nodes(group: ProcessGroup, container: str, params: Dict[str, Dict[str, object]]) -> None:
    """The four control nodes: one process each (``processes``) or one control_container (``composed``)."""
    if container == "processes":
        for n in CONTROL_NODES:
            group.start(n, "rabbit_control", n, ros_args(n, params[n]))
    elif container == "composed":
        # One process, one executor; each node keeps its name and parameters (node-qualified, as in a
        # component container's parameter file).
        args = ["--ros-args"]
        for n in CONTROL_NODES:
            for k, v in params[n].items():
                args += ["-p", f"{n}:{k}:={param_text(v)}"]
        group.start("control_container", "rabbit_control", "control_container", args)
    else:
        raise RabbitError(f"--container must be 'processes' or 'composed', got {container!r}")


def run_walk(opt: WalkOptions) -> dict:
    """Run one walk; returns the summary (and writes it to ``opt.summary``)."""
    if opt.mode not in ("lockstep", "realtime"):
        raise RabbitError(f"--mode must be 'lockstep' or 'realtime', got {opt.mode!r}")
    params_file = load_parameters()
    gait_path = str(library_gait_path(opt.gait))
    gait = load_gait(gait_path, expected_fingerprint=params_file.fingerprint())
    rabbit = RabbitModel(params_file)
    q0, v0, contact0 = initial_state(gait, opt.start, rabbit)
    params = _node_parameters(opt, gait_path, q0, v0, contact0)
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
        env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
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
        summary = _watch(opt, gait, rabbit, group, timeout, t_wall0, start=lambda: start_graph(group, opt, params))
        summary["wall_time_s"] = time.monotonic() - t_wall0
        codes = group.stop(first=("sim_bridge",))
    try:
        summary["bridge_final"] = json.loads((log_dir / "bridge_final.json").read_text())
    except (OSError, ValueError):
        summary["bridge_final"] = None
    if opt.mode == "realtime" and summary["bridge_final"]:
        summary.update(realtime_figures(summary["bridge_final"]))
    summary.update({"mode": opt.mode, "container": opt.container, "gait": gait.name, "law": opt.law,
                    "start": opt.start, "ros_domain_id": domain, "log_dir": str(log_dir),
                    "design_speed_mps": float(gait.figures.get("speed_mps", float("nan"))),
                    "design_step_length_m": float(gait.figures.get("step_length_m", float("nan"))),
                    "exit_codes": codes})
    if opt.record:
        summary["record"] = str(opt.record)
        summary.update(_recorder_counts(log_dir))
        if summary.get("recording") and summary.get("bridge_final"):
            # The bridge published samples 0..cycle once each on its per-cycle topics (plus
            # re-publications of a waiting sample), and every control node answers each sample once;
            # the last sample's answers may still have been in flight when the bridge stopped.
            n = summary["bridge_final"]["samples_published"]
            summary["recording"]["published_per_cycle_topic"] = n
            summary["recording"]["lost"] = {t: n - c for t, c in summary["recording"]["recorded"].items()
                                            if t in _PER_CYCLE and n - c > 1}
    if opt.summary:
        Path(opt.summary).parent.mkdir(parents=True, exist_ok=True)
        Path(opt.summary).write_text(json.dumps(summary, indent=2, default=float) + "\n")
    return summary


_PER_CYCLE = (topics.HW_SENSORS, topics.SIM_JOINT_STATES, topics.SIM_PLANT, topics.JOINT_STATES, topics.CONTACTS,
              topics.STATE, topics.PHASE, topics.HZD_STATUS, topics.HW_COMMAND)


def realtime_figures(final: dict) -> dict:
    """Deadline misses and latency of a real-time run, from the bridge's final counters (the whole
    run; its periodic /rabbit/sim/status can be up to a second old). A miss is a tick whose command
    had not arrived; latency is command reception minus sample publication, on the bridge's clock."""
    ticks = int(final.get("realtime_ticks") or 0)
    return {"realtime_ticks": ticks,
            "deadline_miss_ratio": int(final["commands_missing"]) / ticks if ticks else float("nan"),
            "latency_p50_ms": final["latency_p50_ms"], "latency_p99_ms": final["latency_p99_ms"],
            "latency_max_ms": final["latency_max_ms"], "latency_samples": final["latency_samples"]}


def _recorder_counts(log_dir: Path) -> dict:
    p = log_dir / "recorder_counts.json"
    try:
        return {"recording": json.loads(p.read_text())}
    except (OSError, ValueError):
        return {"recording": None}


def _signal_start_when_connected(node, executor, group: ProcessGroup, opt: WalkOptions, watched, *,
                                 timeout_s: float = 60.0) -> None:
    """Wait until the control path is connected, every topic we watch has its publisher and, when
    recording, the recorder says it is ready; then tell the bridge to start (sample 0)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Empty, String
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pub = node.create_publisher(Empty, "/rabbit/sim/start", latched)
    recorder_ready = {"ok": not opt.record}
    node.create_subscription(String, "/rabbit/recorder/ready", lambda m: recorder_ready.update(ok=True), latched)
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
        ok = recorder_ready["ok"] and all(node.count_publishers(t) >= 1 for t in watched)
        ok = ok and all(node.count_publishers(t) >= 1 and node.count_subscribers(t) >= 1 for t in control_path)
        if ok:
            t_settle = time.monotonic() + 0.3   # discovery seen; let the endpoints match
            while time.monotonic() < t_settle:
                executor.spin_once(timeout_sec=0.05)
            pub.publish(Empty())
            return
    raise LaunchError(f"the graph did not connect within {timeout_s:.0f} s; see the logs in {group.log_dir}")


def _watch(opt: WalkOptions, gait, rabbit: RabbitModel, group: ProcessGroup, timeout: float, t_wall0: float,
           start) -> dict:
    """Subscribe first, then ``start()`` the graph (the bridge waits for this monitor), then watch."""
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rabbit_msgs.msg import BridgeStatus, GaitPhase, HzdStatus, MotorCommand
    from rabbit_msgs.srv import SwitchGait
    from sensor_msgs.msg import JointState

    from rabbit_description.node_support import stamp_cycle

    monitor = WalkMonitor(rabbit, settle_steps=opt.settle_steps, period_s=rabbit.params.sample_period_s)
    truth: Dict[int, tuple] = {}
    status: List[BridgeStatus] = []
    latest = {"phase_cycle": -1, "commands": 0, "phases": 0, "truths": 0, "phase_gaps": 0}
    reliable = opt.mode == "lockstep"
    qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("rabbit_walk", context=ctx)
    # Phases must be seen in order with their truth: keep a short history of truth by cycle.
    pending_phases: List[GaitPhase] = []

    def on_truth(m: JointState) -> None:
        k = stamp_cycle(m.header.stamp)
        latest["truths"] += 1
        truth[k] = (np.array(m.position), np.array(m.velocity))
        monitor.on_cycle(k)
        drain()

    def drain() -> None:
        # A phase waits for the truth of the sample before it (the pre-impact state); if that
        # truth was missed (the monitor joined late), a later truth releases it without one.
        newest = max(truth) if truth else -1
        while pending_phases and (pending_phases[0].cycle - 1 in truth or pending_phases[0].cycle == 0
                                  or newest >= pending_phases[0].cycle):
            ph = pending_phases.pop(0)
            monitor.on_phase(int(ph.cycle), ph.phase, ph.previous_phase, ph.transition, ph.step, ph.reason,
                             truth_before=truth.get(ph.cycle - 1))
            for old in [c for c in truth if c < ph.cycle - 50]:
                del truth[old]

    def on_phase(m: GaitPhase) -> None:
        if m.cycle <= latest["phase_cycle"]:
            return
        if latest["phase_cycle"] >= 0 and m.cycle != latest["phase_cycle"] + 1:
            latest["phase_gaps"] += 1
        latest["phase_cycle"] = m.cycle
        latest["phases"] += 1
        pending_phases.append(m)
        drain()

    def on_status(m: HzdStatus) -> None:
        monitor.on_status(m.cycle, np.array(m.y), m.mode == MotorCommand.MODE_WALK)

    def on_command(m: MotorCommand) -> None:
        latest["commands"] += 1
        monitor.on_command(np.array(m.effort))

    node.create_subscription(JointState, topics.SIM_JOINT_STATES, on_truth, qos)
    node.create_subscription(GaitPhase, topics.PHASE, on_phase, qos)
    node.create_subscription(HzdStatus, topics.HZD_STATUS, on_status, qos)
    node.create_subscription(MotorCommand, topics.HW_COMMAND, on_command, qos)
    node.create_subscription(BridgeStatus, topics.SIM_STATUS, status.append,
                             QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    switch = node.create_client(SwitchGait, topics.SWITCH_GAIT)
    schedule = sorted(opt.gait_schedule)
    switches: List[dict] = []
    executor = rclpy.executors.SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    period = rabbit.params.sample_period_s
    start()
    _signal_start_when_connected(node, executor, group, opt, [topics.SIM_JOINT_STATES, topics.PHASE,
                                                             topics.HZD_STATUS, topics.HW_COMMAND])
    end_reason = "timeout"
    try:
        last_check = 0.0
        while True:
            executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            if now - last_check > 0.5:
                last_check = now
                group.check_alive()
                if not opt.quiet and latest["phase_cycle"] > 0:
                    print(f"\r  sim {latest['phase_cycle'] * period:7.2f} s  steps {monitor.steps:4d}", end="", flush=True)
            if schedule and monitor.steps >= schedule[0][0]:
                step_at, name = schedule.pop(0)
                fut = switch.call_async(SwitchGait.Request(gait=name))
                executor.spin_until_future_complete(fut, timeout_sec=10.0)
                res = fut.result()
                switches.append({"after_step": monitor.steps, "gait": name,
                                 "accepted": bool(res and res.accepted), "message": res.message if res else "no answer"})
            if monitor.fell:
                end_reason = "fell"
                break
            if monitor.steps >= opt.steps:
                end_reason = "steps"
                break
            if opt.duration_s and latest["phase_cycle"] * period >= opt.duration_s:
                end_reason = "duration"
                break
            if now - t_wall0 > timeout:
                break
        # let the latest bridge status arrive
        t_end = time.monotonic() + 0.3
        while time.monotonic() < t_end:
            executor.spin_once(timeout_sec=0.05)
    finally:
        if not opt.quiet:
            print()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    s = monitor.summary()
    s["end_reason"] = end_reason
    s["monitor"] = {"phase_messages": latest["phases"], "truth_messages": latest["truths"],
                    "phase_gaps": latest["phase_gaps"], "command_messages": latest["commands"]}
    s["gait_switches"] = switches
    if status:
        st = status[-1]
        s["bridge"] = {"cycles": int(st.cycle), "commands_applied": int(st.commands_applied),
                       "commands_rejected": int(st.commands_rejected), "commands_late": int(st.commands_late),
                       "commands_missing": int(st.commands_missing), "efforts_saturated": int(st.efforts_saturated),
                       "sensor_republishes": int(st.sensor_republishes), "step_time_p99_us": st.step_time_p99_us}
    return s
