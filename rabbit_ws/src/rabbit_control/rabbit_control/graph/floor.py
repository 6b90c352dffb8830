"""The transport floor: what rclpy itself costs here, measured with tiny relay processes of our own.

    rabbit bench --floor-only [--quick]           (or as the first section of every `rabbit bench`)

Nothing of the real graph runs: a *head* process stands for the bridge and four *relay*
processes for the four control nodes, one process each, every hop a topic of the graph's own
type in the graph's order (RawSensors -> JointState -> HybridState -> GaitPhase ->
MotorCommand), lockstep QoS as the graph's (rabbit_runtime.qos: writers control_qos, readers
control_reader_qos -- best effort on one host), EventsExecutor spin_once loops.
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

The real-time floor (:func:`realtime_floor`, measured by `rabbit bench` right before each
real-time walk, as long as the walk): the same relays in the graph's real-time form -- raw
subscriptions, real-time QoS (``control_qos(lockstep=False)``: best effort, depth 1),
EventsExecutor, SCHED_FIFO at the priorities of the walk's processes where permitted
(rabbit_runtime.process.tune_process: the head at the bridge's, relay i at its node's) --
and a head that ticks every 1.5 ms on the monotonic clock as the bridge does (serves its
executor until ``RT_MARGIN_S`` before the tick, then polls it until the tick: the bridge's own
rabbit_runtime.executor.serve_until; with ``command_poll_s``, as the composed walk's bridge, it also
polls after a tick until its answer is in, from ``command_poll_from_s`` to that long after it) and
publishes tick k's
RawSensors, the tick in its stamp. Two shapes: ``processes=2`` (the head and relay 1, which
answers on ``RT_PONG`` with a MotorCommand: the composed graph's bridge <-> container) and
``processes=5`` (the ring of four relays: one process per control node). Computing nothing,
it measures what the VM's scheduling and rclpy cost a real-time loop here. Counted as the
bridge counts (rabbit_sim_bridge.pacing): a tick is *missed* when the answer carrying its
stamp is not back by the scheduled time of the next tick (ticks the head's loop could not
serve, more than a period late, are skipped and missed); *latency* is the first answer to a
tick minus its publication, on time or late. The first answer ends the start-up; then
``warmup`` ticks, not counted, then the counted ticks (seconds / 1.5 ms). ``cpu_us_per_cycle``: each
process's CPU time (every thread, schedstat) over the counted ticks, per tick.

A real-time relay can also be given work (``relay_work_us``): CPU it burns on every message, on
the path (after the message is taken, before the answer goes out, as a node's core) and off the
path (after the answer, as a node's observer copies and other inputs); and the head
(``head_work_us``) on every first answer to a tick that comes in time, as the bridge integrates its
plant when the command comes (a late answer is held, as the bridge holds a late command: until
22 Dec, evening, the head burnt this work on late answers too), and (``miss_work_us``) at a tick whose
answer did not come, before it publishes, as the bridge integrates the period with the held command
there before its next sample goes out.
With ``observer``, a process on normal scheduling also reads the ring as the walk monitor reads the
graph: the head's sample, the last relay's input and the answer (the monitor's truth, phase and
command), raw, best effort, depth 5000, taken every 5 ms by its loop (rabbit_runtime.lean.RawTakes).
With ``graph_inputs`` (5 processes), each relay also has its node's second input and the graph's two
other outputs: relay 1 publishes a ContactState after its answer, which relay 3 takes (the
commutation's contacts); relay 2 takes relay 3's output (the estimator's phase of the cycle before);
relay 4 takes relay 2's (the controller's state) and publishes an HzdStatus after its answer. The floor then measures
what a graph of that shape and that CPU per process would miss here: ``tools/rt_floor_budget.py``
sweeps it against the real graph (docs/PERFORMANCE.md, "The CPU budget of one process per node").
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from rabbit_control.graph.processes import cpu_ns, cpu_us_per_cycle
from rabbit_description.errors import RabbitError

RELAYS = ("encoder_driver", "estimator", "leg_commutation", "hzd_controller")   # what relay i stands for
HOP_TYPES = ("rabbit_msgs/msg/RawSensors", "sensor_msgs/msg/JointState", "rabbit_msgs/msg/HybridState",
             "rabbit_msgs/msg/GaitPhase", "rabbit_msgs/msg/MotorCommand")        # topic i carries HOP_TYPES[i]
RINGS = ("raw", "typed", "codec")
PING_TOPIC, PONG_TOPIC = "/floor/ping", "/floor/pong"
RT_PING, RT_PONG = "/floor/rt/ping", "/floor/rt/pong"   # the real-time floor of 2 processes (ring: ring_topic("rt", i))
PERIOD_S = 0.0015      # the graph's period (667 Hz)
RT_MARGIN_S = 0.0003   # the bridge's spin_margin_s: stop blocking in the executor this long before a tick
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


def _qos(lockstep: bool = True):
    from rabbit_runtime.qos import control_qos
    return control_qos(lockstep=lockstep)


def _reader_qos():
    """The lockstep floor's subscriptions: what the graph's own readers use (rabbit_runtime.qos: best effort on
    one host, the writers reliable), so the floor stays the graph's shape with its QoS, computing nothing."""
    from rabbit_runtime.qos import control_reader_qos, lockstep_readers_reliable
    return control_reader_qos(lockstep=True, reliable=lockstep_readers_reliable("auto"))


def _stamp_relay(type_out: str):
    """Raw bytes in -> raw bytes of ``type_out`` out: a template of the output type with the
    input's stamp bytes copied in (no deserialisation)."""
    from rclpy.serialization import serialize_message
    template = serialize_message(sample_message(type_out))
    head, tail = template[:STAMP.start], template[STAMP.stop:]
    return lambda b: head + b[STAMP] + tail


def _stamp(tick: int) -> bytes:
    """header.stamp's CDR bytes for cycle/tick ``tick`` (its time at 1.5 ms a tick)."""
    sec, nsec = divmod(tick * 1_500_000, 1_000_000_000)
    return sec.to_bytes(4, "little", signed=True) + nsec.to_bytes(4, "little")


def _tick_of(stamp: bytes) -> int:
    sec, nsec = int.from_bytes(stamp[:4], "little", signed=True), int.from_bytes(stamp[4:], "little")
    return (sec * 1_000_000_000 + nsec) // 1_500_000


def _init(name: str):
    import rclpy
    from rclpy.experimental.events_executor import EventsExecutor
    from rclpy.signals import SignalHandlerOptions
    # no rclpy signal handlers: SIGTERM keeps its default action (a spinning EventsExecutor ignored it)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(name)
    return rclpy, node, EventsExecutor


# ---- a relay process ------------------------------------------------------------------------------
def relay_main(index: int, lifetime_s: float, *, realtime_priority: Optional[int] = None,
               work_before_us: float = 0.0, work_after_us: float = 0.0, graph_inputs: bool = False) -> int:
    """Relay ``index`` (1..4): forwards topic index-1 to topic index on every ring; relay 1 also
    answers the ping-pong. Ends after ``lifetime_s`` or when its parent is gone.
    ``realtime_priority`` not None: the real-time floor's relay instead (:func:`_realtime_relay`),
    with its work per message."""
    rclpy, node, Executor = _init(f"floor_{RELAYS[index - 1]}")
    if realtime_priority is not None:
        return _realtime_relay(node, Executor, index, lifetime_s, realtime_priority, work_before_us, work_after_us,
                               graph_inputs)
    if work_before_us or work_after_us or graph_inputs:
        raise FloorError("floor: relay work is for the real-time floor's relays only")
    qos, rqos = _qos(), _reader_qos()
    t_in, t_out = HOP_TYPES[index - 1], HOP_TYPES[index]
    cls_in, cls_out = _msg_class(t_in), _msg_class(t_out)

    # raw: the output type's bytes with the input's stamp copied in (no deserialisation)
    raw_pub, forward = node.create_publisher(cls_out, ring_topic("raw", index), qos), _stamp_relay(t_out)
    node.create_subscription(cls_in, ring_topic("raw", index - 1), lambda b: raw_pub.publish(forward(b)), rqos, raw=True)
    # typed: rclpy builds a message of the input type; we publish a filled one of the output type
    out = sample_message(t_out)
    typed_pub = node.create_publisher(cls_out, ring_topic("typed", index), qos)

    def on_typed(m):
        out.header.stamp = m.header.stamp
        typed_pub.publish(out)
    node.create_subscription(cls_in, ring_topic("typed", index - 1), on_typed, rqos)
    # codec: decode the input's fields, encode the output's from plain values
    dec, enc = _codec(t_in).decode, _codec(t_out)
    fields = list(enc.decode(forward(bytes(12))))   # plain Python values of the output's template
    if "name" in enc.field_names:         # JointState: the codec's own default, so its template bytes are used
        fields[enc.field_names.index("name")] = enc.defaults().name
    encode = enc.encode
    codec_pub = node.create_publisher(cls_out, ring_topic("codec", index), qos)

    def on_codec(b):
        m = dec(b)
        fields[0], fields[1] = m[0], m[1]   # header_stamp_sec, header_stamp_nanosec
        codec_pub.publish(encode(*fields))
    node.create_subscription(cls_in, ring_topic("codec", index - 1), on_codec, rqos, raw=True)
    if index == 1:
        pong, answer = node.create_publisher(_msg_class(HOP_TYPES[-1]), PONG_TOPIC, qos), _stamp_relay(HOP_TYPES[-1])
        node.create_subscription(cls_in, PING_TOPIC, lambda b: pong.publish(answer(b)), rqos, raw=True)
    ex = Executor()
    ex.add_node(node)
    _spin_for(ex, lifetime_s)


def _spin_for(ex, lifetime_s: float) -> None:
    parent, t_end = os.getppid(), time.monotonic() + lifetime_s
    while time.monotonic() < t_end and os.getppid() == parent:
        ex.spin_once(timeout_sec=0.2)
    os._exit(0)  # no orderly rclpy shutdown needed: nothing to flush


def burn_cpu(us: float, clock=time.thread_time_ns) -> None:
    """Spend ``us`` microseconds of this thread's CPU time (a busy loop on its CPU clock: time the
    thread spends preempted does not count, as it would not for real work)."""
    if us <= 0.0:
        return
    end = clock() + int(us * 1e3)
    while clock() < end:
        pass


def _relay_answer(publish, make, before_us: float, after_us: float):
    """A relay's callback: ``before_us`` of CPU, the answer ``publish(make(b))``, ``after_us`` of CPU."""
    if before_us <= 0.0 and after_us <= 0.0:
        return lambda b: publish(make(b))

    def answer(b) -> None:
        burn_cpu(before_us)
        publish(make(b))
        burn_cpu(after_us)
    return answer


SIDE_CONTACTS, SIDE_STATUS = "/floor/rt/side_contacts", "/floor/rt/side_hzd_status"   # graph_inputs' topics


def _realtime_relay(node, Executor, index: int, lifetime_s: float, priority: int,
                    work_before_us: float = 0.0, work_after_us: float = 0.0, graph_inputs: bool = False) -> int:
    """The real-time floor's relay ``index``: raw hop index-1 -> index of the "rt" ring (relay 1
    also RT_PING -> RT_PONG, the 2-process shape), real-time QoS, then SCHED_FIFO ``priority``
    (0: normal scheduling) on every thread, as the graph's nodes tune themselves. On every message it
    burns ``work_before_us`` of CPU before its answer and ``work_after_us`` after it; with
    ``graph_inputs``, its node's second input and other output too (module docstring)."""
    from rabbit_runtime.process import tune_process
    qos = _qos(lockstep=False)
    t_in, t_out = HOP_TYPES[index - 1], HOP_TYPES[index]
    cls_in = _msg_class(t_in)
    pub, forward = node.create_publisher(_msg_class(t_out), ring_topic("rt", index), qos), _stamp_relay(t_out)
    publish = pub.publish
    if graph_inputs:
        side_out = {1: (SIDE_CONTACTS, "rabbit_msgs/msg/ContactState"), 4: (SIDE_STATUS, "rabbit_msgs/msg/HzdStatus")}
        side_in = {2: (ring_topic("rt", 3), HOP_TYPES[3]), 3: (SIDE_CONTACTS, "rabbit_msgs/msg/ContactState"),
                   4: (ring_topic("rt", 2), HOP_TYPES[2])}
        if index in side_out:
            topic, type_name = side_out[index]
            side_pub, side_make = node.create_publisher(_msg_class(type_name), topic, qos), _stamp_relay(type_name)

            def publish(b, _main=pub.publish, _side=side_pub.publish, _make=side_make):
                _main(b)
                _side(_make(b))   # the stamp of the answer: a template of the side type with it
        if index in side_in:
            topic, type_name = side_in[index]
            node.create_subscription(_msg_class(type_name), topic, lambda _b: None, qos, raw=True)
    node.create_subscription(cls_in, ring_topic("rt", index - 1),
                             _relay_answer(publish, forward, work_before_us, work_after_us), qos, raw=True)
    if index == 1:
        pong, answer = node.create_publisher(_msg_class(HOP_TYPES[-1]), RT_PONG, qos), _stamp_relay(HOP_TYPES[-1])
        node.create_subscription(cls_in, RT_PING, _relay_answer(pong.publish, answer, work_before_us, work_after_us),
                                 qos, raw=True)
    ex = Executor()
    ex.add_node(node)
    _log_tuning(tune_process(realtime_priority=priority))
    _spin_for(ex, lifetime_s)
    return 0


def observer_main(relays: int, lifetime_s: float) -> int:
    """The floor's observer (module docstring): normal scheduling, takes what it reads every 5 ms."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rabbit_runtime.lean import RawTakes
    from rabbit_control.graph.bringup import MonitorTakes   # its take period: the walk monitor's
    rclpy, node, Executor = _init("floor_observer")
    takes_node = rclpy.create_node("floor_observer_takes", start_parameter_services=False, enable_rosout=False)
    takes = RawTakes(takes_node)
    qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.BEST_EFFORT)
    read = ((RT_PING, HOP_TYPES[0]), (RT_PONG, HOP_TYPES[-1])) if relays == 1 else \
        ((ring_topic("rt", 0), HOP_TYPES[0]), (ring_topic("rt", relays - 1), HOP_TYPES[relays - 1]),
         (ring_topic("rt", relays), HOP_TYPES[relays]))
    for topic, type_name in read:   # taken and dropped: what costs is the taking
        takes.add(_msg_class(type_name), topic, qos, lambda _data, _info: None)
    ex = Executor()
    ex.add_node(node)
    parent, t_end = os.getppid(), time.monotonic() + lifetime_s
    while time.monotonic() < t_end and os.getppid() == parent:
        ex.spin_once(timeout_sec=MonitorTakes.TAKE_PERIOD_S)
        takes.take_all()
    os._exit(0)


def _log_tuning(outcome: Dict[str, str]) -> None:
    """The 'process:' line the graph's nodes log (the bench reads it from the logs)."""
    print("process: " + "; ".join(f"{k} {v}" for k, v in outcome.items()), flush=True)


# ---- the head process -----------------------------------------------------------------------------
class _Head:
    def __init__(self, relay_pids: Dict[str, int]):
        from rclpy.serialization import serialize_message
        self.rclpy, self.node, Executor = _init("floor_bridge")
        self.serialize = serialize_message
        self.relay_pids = relay_pids
        self.cycle = 0
        qos, rqos = _qos(), _reader_qos()
        self.got: List[bytes] = []
        self.pubs, self.sample = {}, {}
        cls0, cls_last = _msg_class(HOP_TYPES[0]), _msg_class(HOP_TYPES[-1])
        for ring in RINGS:
            self.pubs[ring] = self.node.create_publisher(cls0, ring_topic(ring, 0), qos)
            typed = ring == "typed"
            self.node.create_subscription(cls_last, ring_topic(ring, len(RELAYS)), self._typed if typed else self._raw,
                                          rqos, raw=not typed)
        self.pubs["pingpong"] = self.node.create_publisher(cls0, PING_TOPIC, qos)
        self.node.create_subscription(cls_last, PONG_TOPIC, self._raw, rqos, raw=True)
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
                cpu0, t_start = {n: cpu_ns(p) for n, p in procs.items()}, pc()
            self.cycle += 1  # never the same stamp twice in a run: a late answer cannot pass for a new one
            stamp = _stamp(self.cycle)
            if typed:
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(self.cycle * 1_500_000, 1_000_000_000)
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
        cpu1 = {n: cpu_ns(p) for n, p in procs.items()}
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


# ---- the real-time head ------------------------------------------------------------------------------
class _RealtimeHead:
    """The real-time floor's head: a tick every PERIOD_S, tick k's RawSensors out with k in its stamp,
    its answer awaited until the next tick (module docstring)."""

    def __init__(self, relays: int, priority: int, command_poll_s: float = 0.0, command_poll_from_s: float = 0.0,
                 relay_pids: Optional[Dict[str, int]] = None, work_us: float = 0.0, miss_work_us: float = 0.0):
        from rabbit_runtime.process import tune_process
        from rclpy.serialization import serialize_message
        self.rclpy, self.node, Executor = _init("floor_bridge")
        qos = _qos(lockstep=False)
        self.topics = (RT_PING, RT_PONG) if relays == 1 else (ring_topic("rt", 0), ring_topic("rt", relays))
        self.pub = self.node.create_publisher(_msg_class(HOP_TYPES[0]), self.topics[0], qos)
        self.node.create_subscription(_msg_class(HOP_TYPES[-1]), self.topics[1], self._answer, qos, raw=True)
        self.blob = bytearray(serialize_message(sample_message(HOP_TYPES[0])))
        self.ex = Executor()
        self.ex.add_node(self.node)
        self.t0 = 0.0
        self.published: Dict[int, float] = {}   # tick -> publication time, until its first answer
        self.on_time: set = set()
        self.latency: List[float] = []            # [s], first answers of counted ticks
        self.counted_from: Optional[int] = None   # set by the first answer: the start-up is over
        self.warmup = 0
        self.late = 0
        self.command_poll_s, self.command_poll_from_s = float(command_poll_s), float(command_poll_from_s)
        self._sent_at, self._sent = 0.0, -1       # the newest tick published, and when
        self.procs = {"bridge (head)": os.getpid(), **(relay_pids or {})}   # CPU per tick of each
        self.work_us = float(work_us)   # CPU burnt on each first answer in time (the bridge's plant step)
        self.miss_work_us = float(miss_work_us)   # ... and at a tick whose answer is not in, before publishing
        self.tuning = tune_process(realtime_priority=priority)
        _log_tuning(self.tuning)

    def _answer(self, b: bytes) -> None:
        now = time.monotonic()
        k = _tick_of(bytes(b[STAMP]))
        sent = self.published.pop(k, None)
        if sent is None:
            return  # a second answer, or one from before the start-up ended
        on_time = now <= self.t0 + (k + 1) * PERIOD_S   # before the scheduled time of the next tick
        if self.work_us > 0.0 and on_time:
            # the bridge steps its plant on a command in time; a late one it holds for the next tick, where
            # the step is the miss work (pacing.RealtimePacer: late commands HOLD)
            burn_cpu(self.work_us)
        if self.counted_from is None:
            self.counted_from = k + 1 + self.warmup
            return
        if on_time:
            self.on_time.add(k)
        elif k >= self.counted_from:
            self.late += 1
        if k >= self.counted_from:
            self.latency.append(now - sent)

    def _cpu_s(self) -> Dict[str, float]:
        """CPU time [s] of each process of the floor that is still there (processes.cpu_ns)."""
        ns = {n: cpu_ns(p) for n, p in self.procs.items()}
        return {n: v * 1e-9 for n, v in ns.items() if v is not None}

    def _answered(self) -> bool:
        """The newest tick's answer is in (its publication time is popped by the first answer)."""
        return self._sent not in self.published

    def wait_connected(self, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while self.pub.get_subscription_count() < 1 or self.node.count_publishers(self.topics[1]) < 1:
            if time.monotonic() > deadline:
                raise FloorError(f"real-time floor: {self.topics} not connected after {timeout_s:.0f} s")
            self.ex.spin_once(timeout_sec=0.05)

    def run(self, ticks: int, warmup: int, startup_timeout_s: float) -> dict:
        """Tick until ``ticks`` ticks after the start-up and ``warmup`` have been served."""
        from rabbit_runtime.executor import serve_until
        spin, mono, period = self.ex.spin_once, time.monotonic, PERIOD_S
        self.warmup = warmup
        self.t0 = mono() + 0.01
        k, skipped = 0, 0
        cpu0: Optional[Dict[str, float]] = None
        while self.counted_from is None or k < self.counted_from + ticks:
            if cpu0 is None and self.counted_from is not None and k >= self.counted_from:
                cpu0 = self._cpu_s()   # the first counted tick
            tick = self.t0 + k * period
            serve_until(self.ex, tick, RT_MARGIN_S, mono,   # the bridge's wait for its tick
                        poll_from=self._sent_at + self.command_poll_from_s,
                        poll_until=self._sent_at + self.command_poll_s, answered=self._answered)
            lag = mono() - tick
            if lag > period:   # the loop was held up: the ticks it could not serve are skipped (missed)
                n = int(lag // period)
                if self.counted_from is not None:   # those of the counted ticks
                    cf = self.counted_from
                    skipped += max(0, min(k + n, cf + ticks) - max(k, cf))
                k += n
                continue
            if self.miss_work_us > 0.0 and self._sent >= 0 and not self._answered():
                burn_cpu(self.miss_work_us)   # the bridge steps its plant with the held command first
            self.blob[STAMP] = _stamp(k)
            out = bytes(self.blob)
            self.published[k] = self._sent_at = mono()
            self._sent = k
            self.pub.publish(out)
            self.published.pop(k - 1000, None)   # a tick unanswered for 1.5 s: lost, forgotten
            k += 1
            if self.counted_from is None and mono() - self.t0 > startup_timeout_s:
                raise FloorError(f"real-time floor: no answer on {self.topics[1]} in {startup_timeout_s:.0f} s")
        end = self.t0 + k * period   # the last counted tick's deadline: its answer may still come
        while mono() < end:
            spin(timeout_sec=max(0.0, end - mono()))
        cpu = cpu_us_per_cycle(cpu0, self._cpu_s(), ticks) if cpu0 is not None else {}
        counted = range(self.counted_from, self.counted_from + ticks)
        misses = sum(1 for t in counted if t not in self.on_time)
        import numpy as np
        lat = np.asarray(self.latency) * 1e3
        pct = (lambda q: float(np.percentile(lat, q))) if lat.size else (lambda q: float("nan"))
        return {"ticks": ticks, "misses": misses, "deadline_miss_ratio": misses / ticks, "late": self.late,
                "ticks_skipped": skipped, "latency_p50_ms": pct(50), "latency_p99_ms": pct(99),
                "latency_max_ms": float(lat.max()) if lat.size else float("nan"), "latency_samples": int(lat.size),
                "startup_ticks": self.counted_from - warmup, "warmup_ticks": warmup,
                "cpu_us_per_cycle": cpu, "cpu_us_per_cycle_total": sum(cpu.values()),
                "head_tuning": self.tuning}


def realtime_head_main(relays: int, seconds: float, warmup: int, priority: int, out_path: str,
                       connect_timeout_s: float, command_poll_s: float = 0.0, command_poll_from_s: float = 0.0,
                       relay_pids: Optional[Dict[str, int]] = None, work_us: float = 0.0,
                       miss_work_us: float = 0.0) -> int:
    try:
        h = _RealtimeHead(relays, priority, command_poll_s, command_poll_from_s, relay_pids, work_us, miss_work_us)
        h.wait_connected(connect_timeout_s)
        res = h.run(int(round(seconds / PERIOD_S)), warmup, startup_timeout_s=connect_timeout_s)
        Path(out_path).write_text(json.dumps(res, indent=2) + "\n")
    except BaseException:  # noqa: BLE001 -- reported in the log; the bench names it
        import traceback
        traceback.print_exc()
        sys.stdout.flush()
        os._exit(1)
    os._exit(0)  # skip rclpy's teardown of the EventsExecutor (it hung in tests, DESIGN section 7)


# ---- what `rabbit bench` calls ------------------------------------------------------------------------
def _run_head(log_dir: Path, environment: Optional[Callable[[dict], dict]], relays: Dict[str, List[str]],
              head_args: Callable[[Dict[str, int]], List[str]], timeout_s: float, what: str) -> tuple:
    """A private ROS domain; the relays (name -> arguments), then the head (its arguments from the
    relays' pids), all ``python -m rabbit_control.graph.floor``; wait for the head, which writes
    ``floor.json`` in ``log_dir``; end them all. Returns (the head's figures, the environment used)."""
    from rabbit_control.graph.domain import allocate_domain_id
    from rabbit_control.graph.processes import ProcessGroup, tail
    log_dir = Path(log_dir)
    log_dir.mkdir(parents=True, exist_ok=True)
    out_json = log_dir / "floor.json"
    if out_json.exists():
        out_json.unlink()
    with allocate_domain_id() as domain:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        if environment is None:
            env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        else:
            env = environment(env)

        def start(name: str, args: Sequence[str]):
            return group.start_argv(name, [sys.executable, "-m", "rabbit_control.graph.floor", *args])

        with ProcessGroup(log_dir, env=env, grace_s=2.0) as group:
            started = {name: start(f"relay_{name}", args) for name, args in relays.items()}
            head = start("head", [*head_args({n: m.proc.pid for n, m in started.items()}), "--out", str(out_json)])
            deadline = time.monotonic() + timeout_s
            while head.proc.poll() is None:
                for name, m in started.items():
                    if m.proc.poll() is not None:
                        raise FloorError(f"{what}: relay {name} exited with status {m.proc.returncode}; "
                                         f"log {m.log_path}:\n{tail(m.log_path)}")
                if time.monotonic() > deadline:
                    raise FloorError(f"{what}: the head did not finish in time; logs in {log_dir}")
                time.sleep(0.05)
            if head.proc.returncode != 0 or not out_json.exists():
                raise FloorError(f"{what}: the head exited with status {head.proc.returncode}; "
                                 f"log {head.log_path}:\n{tail(head.log_path)}")
            return json.loads(out_json.read_text()), env


def _environment_settings(env: dict) -> dict:
    return {"dds_profile": env.get("FASTRTPS_DEFAULT_PROFILES_FILE") or "Fast DDS default",
            "discovery_range": env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "")}


def realtime_floor(processes: int, seconds: float, log_dir: Path, *, priorities: Optional[Dict[str, dict]] = None,
                   warmup: int = 200, environment: Optional[Callable[[dict], dict]] = None,
                   command_poll_s: float = 0.0, command_poll_from_s: float = 0.0,
                   relay_work_us: Optional[Dict[str, Tuple[float, float]]] = None, head_work_us: float = 0.0,
                   miss_work_us: float = 0.0, observer: bool = False, graph_inputs: bool = False) -> dict:
    """The real-time floor of ``processes`` processes (2: head + relay 1; 5: head + the four relays)
    for ``seconds`` of counted ticks (module docstring).

    ``priorities``: SCHED_FIFO priorities keyed as the graph's nodes (``{"sim_bridge":
    {"realtime_priority": 80}, "encoder_driver": {...}, ...}``, rabbit_control.graph.bringup.priorities):
    the head takes the bridge's, relay i that of the node it stands for (relay 1, the
    encoder_driver's: the composed container's, which tunes itself as its first node); absent
    or empty: normal scheduling. ``environment``: as for :func:`transport_floor`. ``command_poll_from_s``
    to ``command_poll_s`` after each tick [s], the head polls for its answer (until it is in), as the
    walk's bridge does with its parameters of those names (rabbit_control.graph.bringup's
    COMPOSED_COMMAND_POLL_FROM_S, COMPOSED_COMMAND_POLL_S); ``command_poll_s`` 0 = off.
    ``relay_work_us``: relay name -> (us of CPU before its answer, us after it) on every message
    (:func:`burn_cpu`; absent: none); ``head_work_us``: the head's, on each first answer to a tick in time;
    ``miss_work_us``: the head's at a tick whose answer is not in, before it publishes; ``observer``:
    a reader on normal scheduling as the walk monitor; ``graph_inputs`` (5 processes): each relay has its
    node's second input, and the driver's and the controller's second outputs go out (module docstring).
    The figures include ``cpu_us_per_cycle`` per process."""
    if processes not in (2, 1 + len(RELAYS)):
        raise FloorError(f"real-time floor: {processes} processes (2 or {1 + len(RELAYS)})")
    prio = lambda name: int((priorities or {}).get(name, {}).get("realtime_priority", 0))  # noqa: E731
    n_relays = processes - 1
    work = {name: tuple(float(x) for x in (relay_work_us or {}).get(name, (0.0, 0.0))) for name in RELAYS[:n_relays]}
    unknown = sorted(set(relay_work_us or {}) - set(work))
    in_range = [0.0 <= x <= 1e5 for x in (head_work_us, miss_work_us, *(x for w in work.values() for x in w))]
    if unknown or not all(in_range):
        raise FloorError(f"real-time floor: relay work {relay_work_us!r}: relays {list(work)}, 0..1e5 us each "
                         f"(unknown: {unknown}), head work {head_work_us!r} / {miss_work_us!r} us")
    if graph_inputs and n_relays != len(RELAYS):
        raise FloorError(f"real-time floor: the graph's inputs need the {1 + len(RELAYS)}-process shape, not {processes}")
    relays = {name: ["relay", str(i), "--lifetime", str(seconds + 120.0), "--realtime-priority", str(prio(name)),
                     "--work-before-us", str(work[name][0]), "--work-after-us", str(work[name][1]),
                     *(["--graph-inputs"] if graph_inputs else [])]
              for i, name in enumerate(RELAYS[:n_relays], start=1)}
    if observer:
        relays["observer"] = ["observer", str(n_relays), "--lifetime", str(seconds + 120.0)]
    load0 = os.getloadavg()
    t0 = time.monotonic()
    res, env = _run_head(log_dir, environment, relays,
                         lambda pids: ["realtime-head", str(n_relays), "--seconds", str(seconds), "--warmup", str(warmup),
                                       "--pids", json.dumps(pids), "--work-us", str(float(head_work_us)),
                                       "--miss-work-us", str(float(miss_work_us)),
                                       "--realtime-priority", str(prio("sim_bridge")),
                                       "--command-poll-s", str(float(command_poll_s)),
                                       "--command-poll-from-s", str(float(command_poll_from_s))],
                         timeout_s=120.0 + 2.0 * seconds, what="real-time floor")
    res.update(processes=processes, seconds=seconds, period_ms=PERIOD_S * 1e3,
               priorities={"bridge (head)": prio("sim_bridge"), **{n: prio(n) for n in relays}},
               settings={"executor": "events", "qos": "control_qos(lockstep=False): best effort, depth 1",
                         "hops": (["rabbit_msgs/msg/RawSensors", "rabbit_msgs/msg/MotorCommand"] if n_relays == 1
                                  else list(HOP_TYPES)), "spin_margin_ms": RT_MARGIN_S * 1e3,
                         "command_poll_ms": float(command_poll_s) * 1e3,
                         "command_poll_from_ms": float(command_poll_from_s) * 1e3,
                         "relay_work_us": {n: {"before_answer": w[0], "after_answer": w[1]} for n, w in work.items()},
                         "head_work_us": float(head_work_us), "miss_work_us": float(miss_work_us),
                         "observer": bool(observer), "graph_inputs": bool(graph_inputs),
                         **_environment_settings(env)},
               load_average_start=list(load0), wall_s=time.monotonic() - t0)
    return res


def floor_plan(*, quick: bool = False, measurements: Sequence[str] = MEASUREMENTS, pingpong_cycles: Optional[int] = None,
               ring_cycles: Optional[int] = None, rounds: Optional[int] = None) -> Tuple[Dict[str, int], int]:
    """What transport_floor runs with these arguments: ({measurement: cycles}, rounds).

    Raises:
        FloorError: an unknown measurement, or none.
    """
    unknown = [m for m in measurements if m not in MEASUREMENTS]
    if unknown or not measurements:
        raise FloorError(f"floor: unknown measurements {unknown} (known: {MEASUREMENTS})")
    n_ping = pingpong_cycles or (2000 if quick else 10000)
    n_ring = ring_cycles or (1000 if quick else 5000)
    return {m: (n_ping if m == "pingpong_raw" else n_ring) for m in measurements}, rounds or (2 if quick else 5)


def describe_floor(**plan_args) -> str:
    """transport_floor's measurement in words (what it tells ``progress``); the arguments of floor_plan."""
    plan, rounds = floor_plan(**plan_args)
    return (f"transport floor: head + {len(RELAYS)} relay processes, "
            + ", ".join(f"{m} {n} cycles" for m, n in plan.items()) + f", in {rounds} rounds")


def transport_floor(log_dir: Path, *, quick: bool = False, measurements: Sequence[str] = MEASUREMENTS,
                    pingpong_cycles: Optional[int] = None, ring_cycles: Optional[int] = None,
                    rounds: Optional[int] = None, environment: Optional[Callable[[dict], dict]] = None,
                    progress=lambda m: None) -> dict:
    """Start the four relays and the head in a private ROS domain, run ``measurements``, end them all.

    ``environment``: the process environment of the graph being compared with (e.g. its DDS
    profile), applied to ours after ROS_DOMAIN_ID is set; default: localhost discovery."""
    plan_args = dict(quick=quick, measurements=measurements, pingpong_cycles=pingpong_cycles,
                     ring_cycles=ring_cycles, rounds=rounds)
    plan, rounds = floor_plan(**plan_args)
    warmup = 100 if quick else 300
    load0 = os.getloadavg()
    t0 = time.monotonic()
    total = sum(plan.values())
    lifetime = 120.0 + total / 100.0
    relays = {name: ["relay", str(i), "--lifetime", str(lifetime)] for i, name in enumerate(RELAYS, start=1)}
    progress(describe_floor(**plan_args))
    res, env = _run_head(log_dir, environment, relays,
                         lambda pids: ["head", "--pids", json.dumps(pids), "--plan", json.dumps(plan),
                                       "--rounds", str(rounds), "--warmup", str(warmup)],
                         timeout_s=90.0 + total / 50.0, what="floor")
    res["settings"] = {"processes": 1 + len(RELAYS), "hop_types": list(HOP_TYPES), "executor": "events",
                       "qos": "writers control_qos(lockstep=True): reliable, keep last 2000; readers "
                              f"{_reader_qos().reliability.name.lower()}, as the graph's own (rabbit_runtime.qos)",
                       "warmup_cycles": warmup,
                       "rounds": rounds, "scheduling": "normal", **_environment_settings(env)}
    res["load_average_start"] = list(load0)
    res["wall_s"] = time.monotonic() - t0
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="transport-floor processes (started by `rabbit bench`)")
    sub = ap.add_subparsers(dest="role", required=True)
    r = sub.add_parser("relay")
    r.add_argument("index", type=int, choices=range(1, len(RELAYS) + 1))
    r.add_argument("--lifetime", type=float, default=300.0)
    r.add_argument("--realtime-priority", type=int, default=None,
                   help="the real-time floor's relay, at this SCHED_FIFO priority (0: normal scheduling)")
    r.add_argument("--work-before-us", type=float, default=0.0,
                   help="real-time relay: CPU to burn on every message before its answer [us]")
    r.add_argument("--work-after-us", type=float, default=0.0,
                   help="real-time relay: CPU to burn on every message after its answer [us]")
    r.add_argument("--graph-inputs", action="store_true",
                   help="real-time relay: its node's second input and other output too")
    o = sub.add_parser("observer")
    o.add_argument("relays", type=int, choices=(1, len(RELAYS)))
    o.add_argument("--lifetime", type=float, default=300.0)
    h = sub.add_parser("head")
    h.add_argument("--pids", required=True, help="JSON: relay name -> pid")
    h.add_argument("--plan", required=True, help="JSON: measurement -> cycles")
    h.add_argument("--rounds", type=int, default=2)
    h.add_argument("--warmup", type=int, default=100)
    h.add_argument("--connect-timeout", type=float, default=30.0)
    h.add_argument("--out", required=True)
    t = sub.add_parser("realtime-head")
    t.add_argument("relays", type=int, choices=(1, len(RELAYS)))
    t.add_argument("--seconds", type=float, required=True, help="counted ticks: seconds / 1.5 ms")
    t.add_argument("--warmup", type=int, default=200, help="ticks after the first answer, not counted")
    t.add_argument("--realtime-priority", type=int, default=0, help="SCHED_FIFO priority (0: normal scheduling)")
    t.add_argument("--command-poll-s", type=float, default=0.0,
                   help="poll for each tick's answer until this long after it [s] (the composed bridge's command_poll_s)")
    t.add_argument("--command-poll-from-s", type=float, default=0.0,
                   help="... beginning this long after the tick [s] (command_poll_from_s)")
    t.add_argument("--connect-timeout", type=float, default=30.0)
    t.add_argument("--pids", default="{}", help="JSON: relay name -> pid (their CPU per tick)")
    t.add_argument("--work-us", type=float, default=0.0, help="CPU to burn on each first answer to a tick in time [us]")
    t.add_argument("--miss-work-us", type=float, default=0.0,
                   help="CPU to burn at a tick whose answer is not in, before publishing [us]")
    t.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    if a.role == "relay":
        return relay_main(a.index, a.lifetime, realtime_priority=a.realtime_priority,
                          work_before_us=a.work_before_us, work_after_us=a.work_after_us,
                          graph_inputs=a.graph_inputs)
    if a.role == "observer":
        return observer_main(a.relays, a.lifetime)
    if a.role == "realtime-head":
        return realtime_head_main(a.relays, a.seconds, a.warmup, a.realtime_priority, a.out, a.connect_timeout,
                                  a.command_poll_s, a.command_poll_from_s, json.loads(a.pids), a.work_us,
                                  a.miss_work_us)
    return head_main(json.loads(a.pids), json.loads(a.plan), a.rounds, a.warmup, a.out, a.connect_timeout)


if __name__ == "__main__":
    raise SystemExit(main())
