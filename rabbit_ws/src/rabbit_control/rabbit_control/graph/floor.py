"""The transport floor: what rclpy itself costs here, measured with tiny relay processes of our own.

    rabbit bench --floor-only [--quick]           (or as the first section of every `rabbit bench`)

Nothing of the real graph runs: a *head* process stands for the bridge and four *relay*
processes for the four control nodes, one process each, every hop a topic of the graph's own
type in the graph's order (RawSensors -> JointState -> HybridState -> GaitPhase ->
MotorCommand), lockstep QoS (rabbit_runtime.qos.control_qos), EventsExecutor spin_once loops.
The head publishes cycle k's sample and waits for the answer to k before sending k+1; a
relay answers each message with one of its own output type carrying the same stamp (the head
checks it: a stale or crossed answer is not counted). Measurements, in one set of processes:

* ``pingpong_raw`` -- two processes (head <-> the first relay), raw CDR both ways: the round
  trip of one hop and back;
* ``ring_raw`` -- the five-process ring, every relay forwarding raw bytes (no deserialisation:
  a template of its output type with the input's stamp bytes copied in) -- the floor of one
  process per node;
* ``ring_typed`` -- the same ring, every relay taking a typed message and publishing a typed
  message (rclpy deserialises and serialises at every hop, as typed node shells do);
* ``ring_codec`` -- the same ring, every relay decoding its input and encoding its output with
  rabbit_runtime.codec (what a raw node shell built on the codec pays for messages).

Figures per measurement: ``cycles_per_s`` (cycles / wall time of the timed window, after a
warm-up), ``loop_p50_us``/``loop_p99_us``/``loop_max_us`` (one cycle as the head saw it:
publish to answer), ``cpu_us_per_cycle`` per process (user + system time of every thread,
from /proc/<pid>/task/*/schedstat, over the window / cycles) and their total. The head runs
in its own process too, so the bench process's own work does not enter the figures.
Normal scheduling; the figures move with the machine's load (reported beside them).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence

from rabbit_description.errors import RabbitError

RELAYS = ("encoder_driver", "estimator", "leg_commutation", "hzd_controller")   # what relay i stands for
HOP_TYPES = ("rabbit_msgs/msg/RawSensors", "sensor_msgs/msg/JointState", "rabbit_msgs/msg/HybridState",
             "rabbit_msgs/msg/GaitPhase", "rabbit_msgs/msg/MotorCommand")        # topic i carries HOP_TYPES[i]
RINGS = ("raw", "typed", "codec")
PING_TOPIC, PONG_TOPIC = "/floor/ping", "/floor/pong"
STAMP = slice(4, 12)   # header.stamp (sec, nanosec) in a CDR buffer: right after the encapsulation header


class FloorError(RabbitError):
    """A floor measurement could not be completed (a relay died, the ring did not connect or stalled)."""


def ring_topic(ring: str, i: int) -> str:
    return f"/floor/{ring}/t{i}"


def _msg_class(type_name: str):
    import importlib
    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def _codec(type_name: str):
    from rabbit_runtime.codec import codec_for, joint_state_codec
    return joint_state_codec() if type_name.endswith("JointState") else codec_for(type_name)


def sample_message(type_name: str):
    """A message of the type as the graph fills it (sizes matter here, not values): JointState with
    the 7 names, positions and velocities; GaitPhase with a transition reason."""
    msg = _msg_class(type_name)()
    if type_name.endswith("JointState"):
        from rabbit_description.urdf import JOINT_NAMES
        msg.name = list(JOINT_NAMES)
        msg.position = [0.1 * i for i in range(7)]
        msg.velocity = [0.2 * i for i in range(7)]
    elif type_name.endswith("GaitPhase"):
        msg.reason = "touchdown right, theta 0.19 rad"
    return msg


def _qos():
    from rabbit_runtime.qos import control_qos
    return control_qos(lockstep=True)


def _init(name: str):
    import rclpy
    from rclpy.experimental.events_executor import EventsExecutor
    from rclpy.signals import SignalHandlerOptions
    # no rclpy signal handlers: SIGTERM keeps its default action (a spinning EventsExecutor ignored it)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(name)
    return rclpy, node, EventsExecutor


# ---- a relay process ------------------------------------------------------------------------------
def relay_main(index: int, lifetime_s: float) -> int:
    """Relay ``index`` (1..4): forwards topic index-1 to topic index on every ring; relay 1 also
    answers the ping-pong. Ends after ``lifetime_s`` or when its parent is gone."""
    from rclpy.serialization import serialize_message
    rclpy, node, Executor = _init(f"floor_{RELAYS[index - 1]}")
    qos = _qos()
    t_in, t_out = HOP_TYPES[index - 1], HOP_TYPES[index]
    cls_in, cls_out = _msg_class(t_in), _msg_class(t_out)

    # raw: the output type's bytes with the input's stamp copied in (no deserialisation)
    template = serialize_message(sample_message(t_out))
    head, tail = template[:STAMP.start], template[STAMP.stop:]
    raw_pub = node.create_publisher(cls_out, ring_topic("raw", index), qos)
    node.create_subscription(cls_in, ring_topic("raw", index - 1),
                             lambda b: raw_pub.publish(head + b[STAMP] + tail), qos, raw=True)
    # typed: rclpy builds a message of the input type; we publish a filled one of the output type
    out = sample_message(t_out)
    typed_pub = node.create_publisher(cls_out, ring_topic("typed", index), qos)

    def on_typed(m):
        out.header.stamp = m.header.stamp
        typed_pub.publish(out)
    node.create_subscription(cls_in, ring_topic("typed", index - 1), on_typed, qos)
    # codec: decode the input's fields, encode the output's from plain values
    dec, enc = _codec(t_in).decode, _codec(t_out)
    fields = list(enc.decode(template))   # plain Python values
    if "name" in enc.field_names:         # JointState: the codec's own default, so its template bytes are used
        fields[enc.field_names.index("name")] = enc.defaults().name
    encode = enc.encode
    codec_pub = node.create_publisher(cls_out, ring_topic("codec", index), qos)

    def on_codec(b):
        m = dec(b)
        fields[0], fields[1] = m[0], m[1]   # header_stamp_sec, header_stamp_nanosec
        codec_pub.publish(encode(*fields))
    node.create_subscription(cls_in, ring_topic("codec", index - 1), on_codec, qos, raw=True)
    if index == 1:
        pong_template = serialize_message(sample_message("rabbit_msgs/msg/MotorCommand"))
        p_head, p_tail = pong_template[:STAMP.start], pong_template[STAMP.stop:]
        pong = node.create_publisher(_msg_class("rabbit_msgs/msg/MotorCommand"), PONG_TOPIC, qos)
        node.create_subscription(cls_in, PING_TOPIC, lambda b: pong.publish(p_head + b[STAMP] + p_tail), qos,
                                 raw=True)
    ex = Executor()
    ex.add_node(node)
    parent, t_end = os.getppid(), time.monotonic() + lifetime_s
    while time.monotonic() < t_end and os.getppid() == parent:
        ex.spin_once(timeout_sec=0.2)
    os._exit(0)  # no orderly rclpy shutdown needed: nothing to flush


# ---- the head process -----------------------------------------------------------------------------
def _cpu_ns(pid: int) -> Optional[int]:
    """On-CPU time of every thread of a process [ns] (schedstat), or None if it is gone."""
    total = 0
    try:
        for task in os.listdir(f"/proc/{pid}/task"):
            try:
                with open(f"/proc/{pid}/task/{task}/schedstat") as f:
                    total += int(f.read().split()[0])
            except (OSError, ValueError, IndexError):
                pass  # a thread that just ended
    except OSError:
        return None
    if total == 0:  # no schedstat (kernel without CONFIG_SCHEDSTATS): clock ticks of /proc/<pid>/stat
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            total = (int(fields[11]) + int(fields[12])) * 1_000_000_000 // os.sysconf("SC_CLK_TCK")
        except (OSError, IndexError, ValueError):
            return None
    return total


class _Head:
    def __init__(self, relay_pids: Dict[str, int]):
        from rclpy.serialization import serialize_message
        self.rclpy, self.node, Executor = _init("floor_bridge")
        self.serialize = serialize_message
        self.relay_pids = relay_pids
        self.cycle = 0
        qos = _qos()
        self.got: List[bytes] = []
        self.pubs, self.sample = {}, {}
        cls0, cls_last = _msg_class(HOP_TYPES[0]), _msg_class(HOP_TYPES[-1])
        for ring in RINGS:
            self.pubs[ring] = self.node.create_publisher(cls0, ring_topic(ring, 0), qos)
            typed = ring == "typed"
            self.node.create_subscription(cls_last, ring_topic(ring, len(RELAYS)), self._typed if typed else self._raw,
                                          qos, raw=not typed)
        self.pubs["pingpong"] = self.node.create_publisher(cls0, PING_TOPIC, qos)
        self.node.create_subscription(cls_last, PONG_TOPIC, self._raw, qos, raw=True)
        self.ex = Executor()
        self.ex.add_node(self.node)

    def _raw(self, b: bytes) -> None:
        self.got.append(bytes(b[STAMP]))

    def _typed(self, m) -> None:
        self.got.append(m.header.stamp.sec.to_bytes(4, "little", signed=True)
                        + m.header.stamp.nanosec.to_bytes(4, "little"))

    def wait_connected(self, timeout_s: float) -> None:
        topics = [PING_TOPIC, PONG_TOPIC] + [ring_topic(r, i) for r in RINGS for i in range(len(RELAYS) + 1)]
        deadline = time.monotonic() + timeout_s
        while True:
            missing = [t for t in topics if self.node.count_publishers(t) < 1 or self.node.count_subscribers(t) < 1]
            if not missing:
                return
            if time.monotonic() > deadline:
                raise FloorError(f"floor: topics not connected after {timeout_s:.0f} s: {missing[:4]}...")
            self.ex.spin_once(timeout_sec=0.05)

    def measure(self, what: str, cycles: int, warmup: int, timeout_s: float) -> dict:
        """Lockstep: cycle k's sample out, its answer back, then k+1. Warm-up cycles are re-sent if
        lost (volatile endpoints just matched); in the timed window a lost answer is an error.
        Returns the window's raw figures (``combine`` turns rounds of them into the result)."""
        pub = self.pubs["pingpong" if what == "pingpong_raw" else what.split("_", 1)[1]]
        typed = what == "ring_typed"
        msg = sample_message(HOP_TYPES[0])
        blob = bytearray(self.serialize(msg))
        spin, pc = self.ex.spin_once, time.perf_counter
        procs = {"bridge (head)": os.getpid(),
                 **({RELAYS[0]: self.relay_pids[RELAYS[0]]} if what == "pingpong_raw" else self.relay_pids)}
        dts: List[float] = []
        resends = 0
        deadline = time.monotonic() + timeout_s
        cpu0 = t_start = None
        for k in range(warmup + cycles):
            if k == warmup:
                cpu0, t_start = {n: _cpu_ns(p) for n, p in procs.items()}, pc()
            self.cycle += 1  # never the same stamp twice in a run: a late answer cannot pass for a new one
            sec, nsec = divmod(self.cycle * 1_500_000, 1_000_000_000)
            stamp = sec.to_bytes(4, "little", signed=True) + nsec.to_bytes(4, "little")
            if typed:
                msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nsec
            else:
                blob[STAMP] = stamp
                out = bytes(blob)
            self.got.clear()
            t0 = pc()
            pub.publish(msg if typed else out)
            last_send = t0
            while True:
                if self.got:
                    if stamp in self.got:
                        break
                    self.got.clear()  # answers to an earlier (re-sent) cycle
                spin(timeout_sec=0.5)
                now = pc()
                if not self.got and now - last_send > 0.5:
                    if k >= warmup:
                        raise FloorError(f"floor {what}: no answer to cycle {k} within 0.5 s in the timed window")
                    resends += 1
                    pub.publish(msg if typed else out)
                    last_send = now
                if time.monotonic() > deadline:
                    raise FloorError(f"floor {what}: {k} of {warmup + cycles} cycles in {timeout_s:.0f} s")
            if k >= warmup:
                dts.append(pc() - t0)
        wall = pc() - t_start
        cpu1 = {n: _cpu_ns(p) for n, p in procs.items()}
        cpu = {n: cpu1[n] - cpu0[n] for n in procs if cpu0.get(n) is not None and cpu1.get(n) is not None}
        return {"dts": dts, "wall": wall, "cpu_ns": cpu, "resends": resends, "processes": len(procs)}


def combine(rounds: List[dict]) -> dict:
    """Rounds of one measurement -> its figures (cycles / summed wall time, percentiles of all cycles)."""
    import numpy as np
    d = np.asarray([x for r in rounds for x in r["dts"]]) * 1e6
    cycles, wall = int(d.size), sum(r["wall"] for r in rounds)
    cpu: Dict[str, float] = {}
    for r in rounds:
        for n, ns in r["cpu_ns"].items():
            cpu[n] = cpu.get(n, 0.0) + ns
    cpu = {n: v / cycles / 1e3 for n, v in cpu.items()}
    return {"cycles_per_s": cycles / wall, "cycles": cycles, "wall_s": wall, "rounds": len(rounds),
            "loop_mean_us": float(d.mean()), "loop_p50_us": float(np.percentile(d, 50)),
            "loop_p99_us": float(np.percentile(d, 99)), "loop_max_us": float(d.max()), "cpu_us_per_cycle": cpu,
            "cpu_us_per_cycle_total": float(sum(cpu.values())),
            "warmup_resends": sum(r["resends"] for r in rounds), "processes": rounds[0]["processes"]}


MEASUREMENTS = ("pingpong_raw", "ring_raw", "ring_typed", "ring_codec")


def head_main(relay_pids: Dict[str, int], plan: Dict[str, int], rounds: int, warmup: int, out_path: str,
              connect_timeout_s: float) -> int:
    """``plan``: measurement -> cycles. The measurements take turns, ``rounds`` times, each round a
    share of the cycles (load that comes and goes on a shared machine then falls on all of them
    alike, and their ratios keep their meaning); the first round of each starts with ``warmup``."""
    try:
        h = _Head(relay_pids)
        h.wait_connected(connect_timeout_s)
        acc: Dict[str, List[dict]] = {w: [] for w in plan}
        for r in range(rounds):
            for what, n in plan.items():
                share = n // rounds + (1 if r < n % rounds else 0)
                acc[what].append(h.measure(what, share, warmup if r == 0 else 20, timeout_s=60.0 + share / 50.0))
        Path(out_path).write_text(json.dumps({w: combine(v) for w, v in acc.items()}, indent=2) + "\n")
    except BaseException:  # noqa: BLE001 -- reported in the log; the bench names it
        import traceback
        traceback.print_exc()
        sys.stdout.flush()
        os._exit(1)
    os._exit(0)  # skip rclpy's teardown of the EventsExecutor (it hung in tests, DESIGN section 7)


# ---- what `rabbit bench` calls ------------------------------------------------------------------------
def transport_floor(log_dir: Path, *, quick: bool = False, measurements: Sequence[str] = MEASUREMENTS,
                    pingpong_cycles: Optional[int] = None, ring_cycles: Optional[int] = None,
                    rounds: Optional[int] = None, environment: Optional[Callable[[dict], dict]] = None,
                    progress=lambda m: None) -> dict:
    """Start the four relays and the head in a private ROS domain, run ``measurements``, end them all.

    ``environment``: the process environment of the graph being compared with (e.g. its DDS
    profile), applied to ours after ROS_DOMAIN_ID is set; default: localhost discovery."""
    from rabbit_control.graph.domain import allocate_domain_id
    from rabbit_control.graph.processes import ProcessGroup, tail
    unknown = [m for m in measurements if m not in MEASUREMENTS]
    if unknown or not measurements:
        raise FloorError(f"floor: unknown measurements {unknown} (known: {MEASUREMENTS})")
    n_ping = pingpong_cycles or (2000 if quick else 10000)
    n_ring = ring_cycles or (1000 if quick else 5000)
    plan = {m: (n_ping if m == "pingpong_raw" else n_ring) for m in measurements}
    rounds = rounds or (2 if quick else 5)
    warmup = 100 if quick else 300
    log_dir = Path(log_dir)
    log_dir.mkdir(parents=True, exist_ok=True)
    out_json = log_dir / "floor.json"
    if out_json.exists():
        out_json.unlink()
    load0 = os.getloadavg()
    t0 = time.monotonic()
    with allocate_domain_id() as domain:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        if environment is None:
            env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        else:
            env = environment(env)
        total = sum(plan.values())
        lifetime = 120.0 + total / 100.0

        def start(name: str, args: Sequence[str]):
            return group.start_argv(name, [sys.executable, "-m", "rabbit_control.graph.floor", *args])

        with ProcessGroup(log_dir, env=env, grace_s=2.0) as group:
            relays = {name: start(f"relay_{name}", ["relay", str(i), "--lifetime", str(lifetime)])
                      for i, name in enumerate(RELAYS, start=1)}
            progress(f"transport floor: head + {len(RELAYS)} relay processes, "
                     + ", ".join(f"{m} {n} cycles" for m, n in plan.items()) + f", in {rounds} rounds")
            head = start("head", ["head", "--pids", json.dumps({n: m.proc.pid for n, m in relays.items()}),
                                  "--plan", json.dumps(plan), "--rounds", str(rounds), "--warmup", str(warmup),
                                  "--out", str(out_json)])
            deadline = time.monotonic() + 90.0 + total / 50.0
            while head.proc.poll() is None:
                for name, m in relays.items():
                    if m.proc.poll() is not None:
                        raise FloorError(f"floor: relay {name} exited with status {m.proc.returncode}; "
                                         f"log {m.log_path}:\n{tail(m.log_path)}")
                if time.monotonic() > deadline:
                    raise FloorError(f"floor: the head did not finish in time; logs in {log_dir}")
                time.sleep(0.05)
            if head.proc.returncode != 0 or not out_json.exists():
                raise FloorError(f"floor: the head exited with status {head.proc.returncode}; "
                                 f"log {head.log_path}:\n{tail(head.log_path)}")
            res = json.loads(out_json.read_text())
    res["settings"] = {"processes": 1 + len(RELAYS), "hop_types": list(HOP_TYPES), "executor": "events",
                       "qos": "control_qos(lockstep=True): reliable, keep last 2000", "warmup_cycles": warmup,
                       "rounds": rounds, "scheduling": "normal",
                       "dds_profile": env.get("FASTRTPS_DEFAULT_PROFILES_FILE") or "Fast DDS default",
                       "discovery_range": env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "")}
    res["load_average_start"] = list(load0)
    res["wall_s"] = time.monotonic() - t0
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="transport-floor processes (started by `rabbit bench`)")
    sub = ap.add_subparsers(dest="role", required=True)
    r = sub.add_parser("relay")
    r.add_argument("index", type=int, choices=range(1, len(RELAYS) + 1))
    r.add_argument("--lifetime", type=float, default=300.0)
    h = sub.add_parser("head")
    h.add_argument("--pids", required=True, help="JSON: relay name -> pid")
    h.add_argument("--plan", required=True, help="JSON: measurement -> cycles")
    h.add_argument("--rounds", type=int, default=2)
    h.add_argument("--warmup", type=int, default=100)
    h.add_argument("--connect-timeout", type=float, default=30.0)
    h.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    if a.role == "relay":
        return relay_main(a.index, a.lifetime)
    return head_main(json.loads(a.pids), json.loads(a.plan), a.rounds, a.warmup, a.out, a.connect_timeout)


if __name__ == "__main__":
    raise SystemExit(main())
