"""A recording played back into a ROS graph, and a lockstep run re-produced from one.

    run_replay(path, rate=1.0, recover=False, ...) -> 0      `rabbit replay FILE` (the replayer node, in-process)
    run_verify(path, recover=False, topics=...) -> Divergence | None     `rabbit replay FILE --verify`

Playback (``Playback``, no rclpy): every recorded topic (or a selection), remapped
(``old:=new``), timed by the bag's log times divided by ``rate`` or as fast as possible,
looped on request, /clock from the bag (``clock="bag"``), generated from the log times
(``"log_time"``) or not at all (``"none"``). The shell is ``rabbit_control.nodes.replayer``.

Verification (DESIGN §5: fed the same sensor messages, fresh nodes publish the same
messages): ``VerifyPlan`` takes from the recording the sensor samples (cycle by cycle),
the recorded outputs of the control nodes, the inputs a user sent while the run went
on (/rabbit/cmd/walk, /rabbit/cmd/gait) and the nodes' parameters (the ``rabbit_graph``
metadata record `rabbit walk --record` writes). ``run_verify`` starts fresh
encoder_driver, estimator, leg_commutation and hzd_controller (their ros2-run
executables, composed or one process each, as recorded) in a ROS domain of their own,
and acts as the bridge: it publishes /clock and the recorded /rabbit/hw/sensors of
cycle k, waits until every output the recording holds for cycle k has been re-produced
(the command answering k last), compares them (``recording.verify.Verifier``: every
field, floats by their bits) in the chain's order, then publishes cycle k + 1. The first
divergence -- topic, cycle, field, both values -- ends the run.

What cannot be re-produced exactly: inputs sent by hand during the run are replayed
before the sample that follows their log time (the recorder's sim clock when they
arrived), which is exact only to within the recorder's lag; a gait switch
(/rabbit/cmd/gait, a result of the SwitchGait service) is re-issued through the fresh
controller's service. Parameters changed while running (torso_offset_rad) are not
recorded. A recording made in real time is verified with the lockstep pacing (each
sample waits for the previous answers): a difference then shows what real-time
scheduling changed.
"""
from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, Iterator, List, Mapping, Optional, Sequence, Tuple

from rabbit_control.errors import RecordingError
from rabbit_control.nodes.specs import CONTROL_NODES
from rabbit_runtime import topics as T
from rabbit_runtime.cycles import default_clock
from rabbit_control.recording.qos import QosProfile
from rabbit_control.recording.reader import BagReader
from rabbit_control.recording.verify import _MISSING, OUTPUT_TOPICS, Divergence, Verifier, cycle_of

CLOCK_MODES = ("bag", "log_time", "none")
CYCLE_NS = default_clock().period_ns  # one control cycle, from the parameter file (CONVENTIONS "Time")
# Inputs a user (or rabbit walk) sends to the control nodes while a run goes on.
INPUT_TOPICS = (T.WALK_COMMAND, T.GAIT_COMMAND)


# ==== playback (the replayer's core) ==================================================
def parse_remaps(items: Iterable[str]) -> Dict[str, str]:
    """``["/a:=/b", ...]`` -> ``{"/a": "/b"}``; empty items are ignored.

    Raises:
        RecordingError: an item is not ``OLD:=NEW`` with absolute topic names, or OLD twice.
    """
    out: Dict[str, str] = {}
    for item in items:
        if not item:
            continue
        old, sep, new = item.partition(":=")
        if not sep or not old.startswith("/") or not new.startswith("/") or len(old) < 2 or len(new) < 2:
            raise RecordingError(f"remap {item!r}: expected OLD:=NEW with absolute topic names "
                                 "(e.g. /rabbit/hw/sensors:=/replay/sensors)")
        if old in out:
            raise RecordingError(f"remap {item!r}: {old} is already remapped to {out[old]}")
        out[old] = new
    return out


def rclpy_qos_settings(profiles: Sequence[QosProfile]) -> Tuple[str, str, int]:
    """(reliability, durability, depth) for a publisher offering what the recorded publishers
    offered: reliable / transient_local only if every recorded profile was; depth their largest
    keep-last depth. When none is known (rosbag2 records ``history: unknown``, depth 0): 1 for a
    latched topic (its last value), else 1000, so that playing as fast as possible does not push
    unacknowledged samples out of a reliable writer's history."""
    rel = "reliable" if profiles and all(p.reliability == "reliable" for p in profiles) else "best_effort"
    dur = ("transient_local" if profiles and all(p.durability == "transient_local" for p in profiles)
           else "volatile")
    depths = [p.depth for p in profiles if p.history == "keep_last" and p.depth > 0]
    return rel, dur, max(depths) if depths else (1 if dur == "transient_local" else 1000)


@dataclass(frozen=True)
class PlayItem:
    """One message to publish: ``due_s`` after the start of the pass (0 when as fast as possible)."""

    due_s: float
    topic: str            # the topic it is published on (after remapping)
    data: bytes           # CDR; for a generated /clock, empty (the shell builds the Clock)
    log_time_ns: int
    generated_clock: bool = False


@dataclass(frozen=True)
class PlayTopic:
    source: str
    topic: str
    type_name: str
    qos_profiles: Tuple[QosProfile, ...]


class Playback:
    """What to publish, where and when, from a BagReader. One ``schedule()`` call is one pass.

    Raises:
        RecordingError: a bad rate, an unknown clock mode, a selected topic that is not in
            the recording, a remap onto a topic of another type.
    """

    def __init__(self, reader: BagReader, *, rate: float = 1.0, fast: bool = False,
                 topics: Optional[Sequence[str]] = None, remap: Mapping[str, str] | Sequence[str] = (),
                 clock: str = "bag") -> None:
        if not (rate > 0 and rate < float("inf")):
            raise RecordingError(f"playback rate must be a positive number, got {rate!r}")
        if clock not in CLOCK_MODES:
            raise RecordingError(f"clock {clock!r}: choose one of {', '.join(CLOCK_MODES)}")
        self.reader, self.rate, self.fast, self.clock = reader, float(rate), bool(fast), clock
        self.remap = dict(remap) if isinstance(remap, Mapping) else parse_remaps(remap)
        recorded = reader.topics
        wanted = [t for t in (topics or []) if t]
        unknown = [t for t in wanted if t not in recorded]
        if unknown:
            raise RecordingError(f"{reader.path}: no topic {', '.join(unknown)} in the recording "
                                 f"(recorded: {', '.join(sorted(recorded))})")
        selected = set(wanted) if wanted else set(recorded)
        selected.discard(T.CLOCK)
        if clock == "bag" and T.CLOCK in recorded:
            selected.add(T.CLOCK)
        bad_remaps = [old for old in self.remap if old not in recorded]
        if bad_remaps:
            raise RecordingError(f"remap of {', '.join(bad_remaps)}: not a topic of the recording")
        self.topics: Dict[str, PlayTopic] = {}
        by_dest: Dict[str, PlayTopic] = {}
        for name in sorted(selected):
            info = recorded[name]
            dest = self.remap.get(name, name)
            pt = PlayTopic(name, dest, info.type_name, tuple(info.qos_profiles))
            other = by_dest.get(dest)
            if other is not None and other.type_name != pt.type_name:
                raise RecordingError(f"remap: {name} ({pt.type_name}) and {other.source} ({other.type_name}) "
                                     f"would both be published on {dest}")
            self.topics[name] = by_dest[dest] = pt
        self.clock_topic = self.remap.get(T.CLOCK, T.CLOCK)
        if clock == "log_time" and self.clock_topic in by_dest and by_dest[self.clock_topic].source != T.CLOCK:
            raise RecordingError(f"remap: {by_dest[self.clock_topic].source} would be published on the generated "
                                 f"clock's topic {self.clock_topic}")

    @property
    def publishes(self) -> Dict[str, str]:
        """``{topic published: type}``, including a generated /clock."""
        out = {pt.topic: pt.type_name for pt in self.topics.values()}
        if self.clock == "log_time":
            out[self.clock_topic] = "rosgraph_msgs/msg/Clock"
        return out

    def schedule(self) -> Iterator[PlayItem]:
        """One pass over the recording, in file order (log-time order for a recorder's file); a
        message whose log time is earlier than its predecessor's is due at once."""
        first: Optional[int] = None
        last_clock = -1
        for m in self.reader.messages(set(self.topics)):
            if first is None:
                first = m.log_time_ns
            due = 0.0 if self.fast else max(0, m.log_time_ns - first) * 1e-9 / self.rate
            if self.clock == "log_time" and m.log_time_ns > last_clock:
                last_clock = m.log_time_ns
                yield PlayItem(due, self.clock_topic, b"", m.log_time_ns, generated_clock=True)
            yield PlayItem(due, self.topics[m.topic].topic, m.data, m.log_time_ns)


def run_replay(path: str | os.PathLike[str], *, rate: float = 1.0, recover: bool = False,
               topics: Optional[Sequence[str]] = None, remap: Sequence[str] = (), loop: bool = False,
               fast: bool = False, clock: str = "bag", delay_s: float = 0.0, quiet: bool = False) -> int:
    """`rabbit replay FILE`: play the recording onto the graph of this ROS_DOMAIN_ID (0 on success)."""
    from rabbit_control.nodes.replayer import play_in_process
    return play_in_process(str(path), rate=rate, recover=recover, topics=list(topics or []), remap=list(remap),
                           loop=loop, fast=fast, clock=clock, delay_s=delay_s, quiet=quiet)


# ==== verification ====================================================================
CycleOf = Callable[[str, bytes], int]


@dataclass
class VerifyPlan:
    """What a recording gives a re-run: sensor samples, recorded outputs, user inputs, parameters."""

    path: Path
    sensors: Dict[int, bytes]                        # cycle -> CDR, contiguous first..last
    outputs: Dict[str, Dict[int, bytes]]             # every output topic recorded, cycles <= last
    inputs: List[Tuple[int, str, bytes]]             # (before sample, topic, CDR), in recorded order
    node_parameters: Dict[str, Dict[str, Any]]
    graph: Dict[str, str]                            # the rabbit_graph record (mode, container, ...)
    first_cycle: int
    last_cycle: int
    types: Dict[str, str] = field(default_factory=dict)   # topic -> pkg/msg/Type, as recorded
    damage: List[str] = field(default_factory=list)

    @classmethod
    def from_reader(cls, reader: BagReader, cycle_of: CycleOf) -> "VerifyPlan":
        """Raises RecordingError: no sensors, a hole in them, conflicting duplicates, no parameters."""
        from rabbit_control.graph.bringup import GRAPH_METADATA
        path = reader.path
        record = dict(reader.metadata.get(GRAPH_METADATA) or {})
        params = recorded_node_parameters(reader)
        if T.HW_SENSORS not in reader.topics:
            raise RecordingError(f"{path}: no {T.HW_SENSORS} in the recording: nothing to feed the nodes")
        present = [t for t in OUTPUT_TOPICS if t in reader.topics]
        wanted = {T.HW_SENSORS, *present, *(t for t in INPUT_TOPICS if t in reader.topics)}
        sensors: Dict[int, bytes] = {}
        outputs: Dict[str, Dict[int, bytes]] = {t: {} for t in present}
        inputs: List[Tuple[int, str, bytes]] = []
        for m in reader.messages(wanted):
            if m.topic in INPUT_TOPICS:
                inputs.append((m.log_time_ns // CYCLE_NS + 1, m.topic, m.data))
                continue
            k = cycle_of(m.topic, m.data)
            into = sensors if m.topic == T.HW_SENSORS else outputs[m.topic]
            prev = into.get(k)
            if prev is not None and prev != m.data:
                raise RecordingError(f"{path}: topic {m.topic}: two different messages recorded for cycle {k}")
            into[k] = m.data   # an identical repeat is a re-published sample (lockstep bridge, nodes' answers)
        if not sensors:
            raise RecordingError(f"{path}: {T.HW_SENSORS} holds no message: nothing to feed the nodes")
        first = min(sensors)
        if first != 0:
            raise RecordingError(f"{path}: the recorded samples start at cycle {first}, not 0: the nodes' state "
                                 "before it is not in the recording, so the run cannot be re-produced")
        # The range every stream covers: a recorder stopped (or a file cut) mid-cycle holds some
        # topics of the last cycles and not others.
        last = min([max(sensors)] + [max(c) for c in outputs.values() if c])
        holes = [k for k in range(first, last + 1) if k not in sensors]
        if holes:
            raise RecordingError(f"{path}: {T.HW_SENSORS} misses cycle {holes[0]} ({len(holes)} cycles missing "
                                 f"between {first} and {last}): the recorder lost samples the nodes received")
        for t in outputs:
            outputs[t] = {k: v for k, v in outputs[t].items() if k <= last}
        return cls(path=path, sensors={k: sensors[k] for k in range(first, last + 1)}, outputs=outputs,
                   inputs=inputs, node_parameters=params, graph={k: v for k, v in record.items() if k != "node_parameters"},
                   first_cycle=first, last_cycle=last, damage=[str(d) for d in reader.damage],
                   types={t: reader.topics[t].type_name for t in wanted})


def recorded_node_parameters(reader: BagReader) -> Dict[str, Dict[str, Any]]:
    """The control nodes' parameters a recording carries: the run's params file (the recorder's
    ``rabbit_params`` record), or, in recordings made before it existed, the JSON of the
    ``rabbit_graph`` record (its legacy ``reliable`` flag is the clock mode, a negative
    ``start_walking_at_s`` is unset).

    Raises:
        RecordingError: no parameters, or not for every control node.
    """
    import yaml
    from rabbit_control.graph.bringup import GRAPH_METADATA
    from rabbit_control.nodes.recorder import PARAMS_METADATA
    path = reader.path
    params_record = reader.metadata.get(PARAMS_METADATA) or {}
    graph_record = reader.metadata.get(GRAPH_METADATA) or {}
    if "params_yaml" in params_record:
        try:
            doc = yaml.safe_load(params_record["params_yaml"]) or {}
            params = {str(n).lstrip("/"): dict(sec.get("ros__parameters") or {}) for n, sec in doc.items()}
        except (yaml.YAMLError, AttributeError, TypeError) as exc:
            raise RecordingError(f"{path}: metadata {PARAMS_METADATA}/params_yaml is not a ROS 2 params file "
                                 f"({str(exc).splitlines()[0]})") from None
    elif "node_parameters" in graph_record:
        try:
            params = json.loads(graph_record["node_parameters"])
            params = {n: _legacy_parameters(dict(v)) for n, v in params.items()}
        except (ValueError, AttributeError, TypeError) as exc:
            raise RecordingError(f"{path}: metadata {GRAPH_METADATA}/node_parameters is not a JSON object "
                                 f"({exc})") from None
    else:
        raise RecordingError(f"{path}: no parameter record of the control nodes ('{PARAMS_METADATA}', written by "
                             "`rabbit walk --record` or a recorder given params_file); without it the run "
                             "cannot be re-produced")
    missing = [n for n in CONTROL_NODES if not isinstance(params.get(n), dict)]
    if missing:
        raise RecordingError(f"{path}: the recorded parameters lack the node(s) {', '.join(missing)}")
    return {n: params[n] for n in CONTROL_NODES}


def _legacy_parameters(values: Dict[str, Any]) -> Dict[str, Any]:
    if "reliable" in values:
        values["mode"] = "lockstep" if values.pop("reliable") else "realtime"
    if isinstance(values.get("start_walking_at_s"), (int, float)) and values["start_walking_at_s"] < 0:
        del values["start_walking_at_s"]
    return values


class CycleCollector:
    """The re-produced outputs, cycle by cycle, into a Verifier -- in the chain's topic order.

    ``on_output`` (any order, any time) buffers; ``flush(k)`` feeds cycle k's buffered
    messages in OUTPUT_TOPICS order (driver, estimator, commutation, controller), so the
    first divergence reported does not depend on DDS delivery order. An exact repeat of
    a message already received for a (topic, cycle) is a node's answer to a re-published
    sample and is dropped.
    """

    def __init__(self, plan: VerifyPlan, compared: Sequence[str], decode: Callable[[str, bytes], Any]) -> None:
        self.plan = plan
        self.compared = tuple(compared)
        self.verifier = Verifier({t: plan.outputs[t] for t in self.compared}, decode=decode)
        self._buffer: Dict[int, List[Tuple[str, bytes]]] = {}
        self._got: Dict[Tuple[str, int], bytes] = {}
        self.flushed = plan.first_cycle - 1
        self.received = 0

    def expected(self, cycle: int) -> List[str]:
        """The output topics the recording holds a message of ``cycle`` on (chain order)."""
        return [t for t in OUTPUT_TOPICS if t in self.plan.outputs and cycle in self.plan.outputs[t]]

    def on_output(self, topic: str, cycle: int, data: bytes) -> None:
        if cycle > self.plan.last_cycle or cycle < self.plan.first_cycle:
            return
        key = (topic, cycle)
        prev = self._got.get(key)
        if prev is not None and prev == data:
            return
        self.received += 1
        if prev is None:
            self._got[key] = data
        if cycle <= self.flushed:   # late: after its cycle was compared (an extra or a second message)
            self._feed(topic, cycle, data)
        else:
            self._buffer.setdefault(cycle, []).append((topic, data))

    def missing(self, cycle: int) -> List[str]:
        return [t for t in self.expected(cycle) if (t, cycle) not in self._got]

    def complete(self, cycle: int) -> bool:
        return not self.missing(cycle)

    def _feed(self, topic: str, cycle: int, data: bytes) -> None:
        if topic in self.compared:
            self.verifier.feed(topic, cycle, data)

    def flush(self, cycle: int) -> Optional[Divergence]:
        """Compare cycle ``cycle``; a recorded output not re-produced is a divergence here."""
        slot = sorted(self._buffer.pop(cycle, []), key=lambda td: OUTPUT_TOPICS.index(td[0]))  # stable
        for topic, data in slot:
            self._feed(topic, cycle, data)
            if self.verifier.divergence is not None:
                break
        self.flushed = max(self.flushed, cycle)
        if self.verifier.divergence is None:
            gone = self.missing(cycle)
            if gone:
                self.verifier.divergence = Divergence(gone[0], cycle, "", "a message", _MISSING,
                                                      "not re-produced (the fresh graph stopped answering)")
        return self.verifier.divergence

    def finish(self) -> Optional[Divergence]:
        return self.verifier.finish(through_cycle=self.plan.last_cycle)


def _installed_type_checks(reader: BagReader, names: Iterable[str]) -> None:
    """Refuse to decode a topic with this build's type when the recording's type hash differs."""
    from rabbit_control.recording.schema import type_hash
    for name in names:
        info = reader.topics[name]
        mine = type_hash(info.type_name)
        if info.type_hash and info.type_hash != mine:
            raise RecordingError(f"{reader.path}: topic {name} was recorded as {info.type_name} with type hash "
                                 f"{info.type_hash}; this build's {info.type_name} is {mine}: the interface "
                                 "changed since the recording, so its messages cannot be re-produced")


def _message_class(type_name: str):
    from rabbit_control.nodes.recorder import message_class
    return message_class(type_name)


def run_verify(path: str | os.PathLike[str], *, recover: bool = False, topics: Sequence[str] = OUTPUT_TOPICS,
               container: Optional[str] = None, log_dir: Optional[str | os.PathLike[str]] = None,
               answer_timeout_s: float = 10.0, connect_timeout_s: float = 60.0,
               quiet: bool = False) -> Optional[Divergence]:
    """`rabbit replay FILE --verify`: the first divergence of a fresh lockstep run from the recording, or None.

    Raises:
        RecordingError: the recording cannot be read (truncated/corrupt without ``recover``),
            lacks what a re-run needs, or names a topic that is not an output of the graph.
        LaunchError: a fresh node cannot be started or dies.
    """
    from rclpy.serialization import deserialize_message

    reader = BagReader(path, recover=recover)
    compared = tuple(dict.fromkeys(t for t in topics if t))
    not_outputs = [t for t in compared if t not in OUTPUT_TOPICS]
    if not_outputs:
        raise RecordingError(f"--verify compares the control nodes' outputs ({', '.join(OUTPUT_TOPICS)}); "
                             f"{', '.join(not_outputs)} is not one of them")
    decoded = [t for t in (T.HW_SENSORS, *OUTPUT_TOPICS) if t in reader.topics]
    _installed_type_checks(reader, decoded)
    classes = {t: _message_class(reader.topics[t].type_name) for t in decoded}
    classes[T.GAIT_COMMAND] = classes[T.WALK_COMMAND] = _message_class("std_msgs/msg/String")

    def decode(topic: str, data: bytes) -> Any:
        try:
            return deserialize_message(data, classes[topic])
        except Exception as exc:  # rclpy raises plain errors on bad CDR
            raise RecordingError(f"{reader.path}: a {topic} message does not decode as "
                                 f"{reader.topics[topic].type_name} ({type(exc).__name__}: {exc})") from None

    plan = VerifyPlan.from_reader(reader, lambda t, d: cycle_of(decode(t, d)))
    absent = [t for t in compared if t not in reader.topics]
    if absent:
        raise RecordingError(f"{reader.path}: not in the recording, so not comparable: {', '.join(absent)}")
    say = (lambda *a: None) if quiet else (lambda msg: print(f"verify: {msg}", flush=True))
    for d in plan.damage:
        say(f"damaged recording: {d}; verifying the readable prefix")
    say(f"{plan.path}: cycles {plan.first_cycle}..{plan.last_cycle} "
        f"({len(plan.sensors)} samples), comparing {', '.join(compared)}")
    for k, topic, data in plan.inputs:
        if k <= plan.last_cycle:
            how = "through the fresh hzd_controller's switch_gait" if topic == T.GAIT_COMMAND else "published"
            say(f"input {topic} {decode(topic, data).data!r} replayed before cycle {max(k, plan.first_cycle)} ({how})")
    collector = CycleCollector(plan, compared, decode)
    run = _LockstepRun(plan, collector, decode, container=container, log_dir=log_dir,
                       answer_timeout_s=answer_timeout_s, connect_timeout_s=connect_timeout_s)
    divergence = run.run()
    if divergence is None:
        divergence = collector.finish()
    if run.t_connected is not None:
        lockstep = max(run.t_end - run.t_connected, 1e-9)
        say(f"fresh {run.container} graph connected in {run.t_connected - run.t_start:.1f} s; "
            f"{run.cycles_run} cycles in {lockstep:.1f} s ({run.cycles_run / lockstep:.0f} cycles/s); "
            f"{collector.verifier.compared} messages compared"
            + (f"; stopped at cycle {divergence.cycle}" if divergence else ""))
    return divergence


class _LockstepRun:
    """The bridge side of a verification: fresh control nodes in their own domain, fed sample by sample."""

    def __init__(self, plan: VerifyPlan, collector: CycleCollector, decode: Callable[[str, bytes], Any], *,
                 container: Optional[str], log_dir: Optional[str | os.PathLike[str]], answer_timeout_s: float,
                 connect_timeout_s: float) -> None:
        self.plan, self.collector, self.decode = plan, collector, decode
        self.container = container or plan.graph.get("container") or "composed"
        self.log_dir = Path(log_dir) if log_dir else Path("out") / "logs" / time.strftime("verify-%Y%m%d-%H%M%S")
        self.answer_timeout_s = answer_timeout_s
        self.connect_timeout_s = connect_timeout_s
        self.t_start = time.monotonic()
        self.t_connected: Optional[float] = None
        self.t_end = self.t_start
        self.cycles_run = 0

    def _params(self) -> Dict[str, Dict[str, Any]]:
        # Lockstep (reliable delivery) whatever the recording's mode: the pacing makes it lockstep.
        return {n: dict(self.plan.node_parameters[n], mode="lockstep", use_sim_time=True) for n in CONTROL_NODES}

    def run(self) -> Optional[Divergence]:
        from rabbit_control.graph.bringup import start_control_nodes, write_params_file
        from rabbit_control.graph.domain import allocate_domain_id
        from rabbit_control.graph.processes import ProcessGroup
        with allocate_domain_id() as domain:
            env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
            env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            with ProcessGroup(self.log_dir, env=env) as group:
                self._domain = domain
                params_file = write_params_file((self.log_dir / "params.yaml").resolve(), self._params())
                start_control_nodes(group, self.container, params_file)
                return self._drive(group, domain)

    def _drive(self, group, domain: int) -> Optional[Divergence]:
        import rclpy
        from rclpy.qos import QoSProfile
        from rosgraph_msgs.msg import Clock

        from rabbit_runtime.qos import command_qos, control_qos
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=domain)
        node = None
        executor = None
        try:
            node = rclpy.create_node("rabbit_replay_verify", context=ctx)
            qos = control_qos(lockstep=True, depth=2000)
            pub_clock = node.create_publisher(Clock, T.CLOCK, control_qos(lockstep=True))
            pub_sensors = node.create_publisher(_message_class("rabbit_msgs/msg/RawSensors"), T.HW_SENSORS,
                                                control_qos(lockstep=True))
            String = _message_class("std_msgs/msg/String")
            pub_walk = node.create_publisher(String, T.WALK_COMMAND, command_qos())
            switch = None
            if any(t == T.GAIT_COMMAND for _, t, _ in self.plan.inputs):
                from rabbit_msgs.srv import SwitchGait
                switch = node.create_client(SwitchGait, T.SWITCH_GAIT)
            for topic in self.plan.outputs:
                node.create_subscription(_message_class(self.plan.types[topic]), topic,
                                         lambda data, topic=topic: self._on_output(topic, data), qos, raw=True)
            executor = _executor(ctx)
            executor.add_node(node)
            self._wait_connected(node, executor, group, switch)
            self.t_connected = time.monotonic()
            inputs = sorted(self.plan.inputs, key=lambda x: x[0])  # stable: recorded order within a cycle
            i_in = 0
            clock = Clock()
            for k in range(self.plan.first_cycle, self.plan.last_cycle + 1):
                while i_in < len(inputs) and inputs[i_in][0] <= k:
                    self._deliver(node, executor, group, pub_walk, switch, inputs[i_in])
                    i_in += 1
                data = self.plan.sensors[k]
                clock.clock = self.decode(T.HW_SENSORS, data).header.stamp
                self._publish_sample(pub_clock, pub_sensors, clock, data)
                divergence = self._await(k, executor, group, lambda: self._publish_sample(pub_clock, pub_sensors,
                                                                                          clock, data))
                self.cycles_run += 1
                if divergence is not None:
                    return divergence
            return None
        finally:
            self.t_end = time.monotonic()
            if executor is not None:
                executor.shutdown()
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown(context=ctx)

    def _on_output(self, topic: str, data: bytes) -> None:
        self.collector.on_output(topic, cycle_of(self.decode(topic, data)), bytes(data))

    @staticmethod
    def _publish_sample(pub_clock, pub_sensors, clock, data: bytes) -> None:
        pub_clock.publish(clock)
        pub_sensors.publish(data)

    def _await(self, k: int, executor, group, republish: Callable[[], None]) -> Optional[Divergence]:
        """Spin until every recorded output of cycle k is in (re-publishing the sample each second), then compare."""
        start = last = time.monotonic()
        while not self.collector.complete(k):
            executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            if now - last > 1.0:
                group.check_alive()
                republish()   # a sample lost while the endpoints were still matching
                last = now
            if now - start > self.answer_timeout_s:
                break
        return self.collector.flush(k)

    def _wait_connected(self, node, executor, group, switch) -> None:
        """Until this node's endpoints are matched with the fresh nodes' (and the service is up, if needed).

        The links between the nodes are not checked from here (composed nodes may deliver them
        in-process); a sample one of them misses while still matching is re-published by ``_await``,
        and the nodes answer a re-published sample again."""
        from rabbit_control.graph.processes import LaunchError
        need_subs = {T.HW_SENSORS: 1, T.CLOCK: 1}
        deadline = time.monotonic() + self.connect_timeout_s
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
            group.check_alive()
            crowd = [t for t in (T.HW_SENSORS, *self.plan.outputs) if node.count_publishers(t) > 1]
            if crowd:
                raise LaunchError(f"ROS domain {self._domain}: more than one publisher on {', '.join(crowd)}: another "
                                  "graph shares the domain, so the re-run would not be isolated")
            ok = all(node.count_publishers(t) >= 1 for t in self.plan.outputs)
            ok = ok and all(node.count_subscribers(t) >= n for t, n in need_subs.items())
            ok = ok and (switch is None or switch.service_is_ready())
            if ok:
                settle = time.monotonic() + 0.3
                while time.monotonic() < settle:
                    executor.spin_once(timeout_sec=0.05)
                return
        raise LaunchError(f"the fresh control nodes did not connect within {self.connect_timeout_s:.0f} s; "
                          f"see the logs in {group.log_dir}")

    def _deliver(self, node, executor, group, pub_walk, switch, item: Tuple[int, str, bytes]) -> None:
        """A recorded user input, before the sample it preceded; given time to arrive."""
        _, topic, data = item
        if topic == T.GAIT_COMMAND:
            from rabbit_msgs.srv import SwitchGait
            name = self.decode(T.GAIT_COMMAND, data).data
            fut = switch.call_async(SwitchGait.Request(gait=name))
            deadline = time.monotonic() + self.answer_timeout_s
            while not fut.done() and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
                group.check_alive()
            if not fut.done():
                raise RecordingError(f"replaying the gait switch to {name!r}: the fresh hzd_controller did not answer")
        else:
            pub_walk.publish(data)
        settle = time.monotonic() + 0.2   # the controller's /rabbit/cmd/gait, or the walk command, reaching its node
        while time.monotonic() < settle:
            executor.spin_once(timeout_sec=0.02)


__all__ = ["Playback", "PlayItem", "PlayTopic", "parse_remaps", "rclpy_qos_settings", "run_replay",
           "VerifyPlan", "CycleCollector", "run_verify", "CLOCK_MODES", "INPUT_TOPICS"]


def _executor(ctx):
    """The bridge side's executor: rclpy's EventsExecutor (driven by spin_once, DESIGN §7) unless
    RABBIT_VERIFY_EXECUTOR=single."""
    import rclpy
    if os.environ.get("RABBIT_VERIFY_EXECUTOR", "events") == "single":
        return rclpy.executors.SingleThreadedExecutor(context=ctx)
    from rclpy.experimental import EventsExecutor
    return EventsExecutor(context=ctx)
