"""Node `recorder`: every topic of the graph, serialized CDR, into MCAP in rosbag2's layout.

    ros2 run rabbit_control recorder --ros-args -p output:=run.mcap -p use_sim_time:=true

Records the graph's topics (rabbit_runtime.topics.RECORDED) plus any topic named in
``topics``, and, with ``discover`` (default), every other topic that appears (checked
once a second). Subscriptions are raw: messages are never deserialised, only written
(rabbit_control.recording.BagWriter). Log time = reception on the node's clock (sim
time with use_sim_time), publish time = the sender's source timestamp. A chunk is
closed at least once a second of wall time, so a recorder killed with SIGKILL loses at
most the last second; on SIGTERM or Ctrl-C the file is completed (summary, indexes).
When every recorded topic has its publisher matched, a latched std_msgs/String
"ready" is published on /rabbit/recorder/ready (rabbit walk waits for it). At the end
the per-topic counts go to ``counts_file`` (JSON) if given. Progress (lockstep flow control, the
bridge's ``recorder_window_cycles``; `rabbit walk` waits for it at the end): std_msgs/UInt64 on
/rabbit/recorder/progress, the samples written on every per-cycle topic recorded (the fewest of
their message counts: a topic whose delivery is held up holds the loop too), at least every
``topics.PROGRESS_EVERY`` and, if it changed, every 0.5 s. ``metadata_file`` (JSON) becomes MCAP
metadata records written before the first message (rabbit walk puts the nodes' parameters there).

Namespaces: the recorder records the graph of its own namespace (``-r __ns:=/robot1``: the
graph's relative topics resolve to /robot1/rabbit/..., /robot1/clock; discovery takes only
topics under /robot1, plus the domain's /diagnostics) and stores every topic under its name in
the default namespace (/robot1/rabbit/hw/sensors as /rabbit/hw/sensors), so a robot's recording
reads, reports, verifies and replays like any other; a ``rabbit_namespace`` metadata record
names the namespace. In the default namespace nothing changes.

Keeping up in real time (issue 11; docs/PERFORMANCE.md, "Recording in real time"): the
recorded topics' raw subscriptions belong to a second node (``<name>_takes``) that no
executor serves; the main loop takes every message waiting on them in a tight loop
(``take_message(raw=True)``: ~2.5 us, against ~120 us of CPU per message for the
SingleThreadedExecutor's dispatch, which rebuilds its wait set for every one) and appends
the bytes to the chunk in progress (``BagWriter.append``: one struct pack, no per-message
Python objects); chunks close by time from the loop. The node itself (timers, /clock for
its sim-time clock, ready, progress) runs on rclpy's EventsExecutor (it cannot serve a
callback that takes the message info, which the publish time needs). QoS asked for:
lockstep reliable, keep last 5000; real time best effort (a reliable reader does not match
the control path's best-effort writers), keep last 5000, volatile: the reader's history
holds 7.5 s of every topic, so a recorder starved for seconds catches up without a loss
as long as the middleware delivered the samples to it. ``counts_file`` also gets the
recorder's CPU time and the most messages one take pass found waiting.
"""
from __future__ import annotations

import importlib
import json
import os
import sys
import time
from pathlib import Path
from typing import Dict

from rclpy.qos import QoSProfile
from std_msgs.msg import String

from rabbit_control.errors import RecordingError
from rabbit_runtime import topics
from rabbit_control.recording.qos import QosProfile
from rabbit_control.recording.writer import BagWriter
from rabbit_description.errors import ParameterError
from rabbit_control.nodes.specs import RECORDER, RecorderConfig
from rabbit_control.nodes.specs import CONTROL_NODES
from rabbit_control.recording.metadata import NAMESPACE_METADATA, PARAMS_METADATA
from rabbit_runtime.lean import RawTakes
from rabbit_runtime.node import RabbitNode, with_graph_clock
from rabbit_runtime.qos import control_qos, latched_qos

READY_TOPIC = topics.RECORDER_READY
QUEUE_DEPTH = 5000
TAKE_PERIOD_S = 0.002   # the take loop's longest sleep: 1.3 samples of 667 Hz wait per topic


def message_class(type_name: str):
    """``pkg/msg/Type`` -> the Python message class."""
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)




def _read_text(path: str, parameter: str) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ParameterError(f"node 'recorder': parameter '{parameter}' {path}: cannot be read ({exc.strerror})") from None


def _read_metadata_file(path: str) -> Dict[str, Dict[str, str]]:
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ParameterError(f"node 'recorder': parameter 'metadata_file' {path}: cannot be read as JSON ({exc})") from None
    if not (isinstance(doc, dict) and all(isinstance(d, dict) and all(isinstance(v, str) for v in d.values())
                                          for d in doc.values())):
        raise ParameterError(f"node 'recorder': parameter 'metadata_file' {path}: must be a JSON object "
                             "{record name: {key: string}}")
    return doc


def check_output_path(path: str, parameter: str, *, suffix: str = "") -> None:
    """Refuse, at node start, an output file that cannot be written: a wrong suffix, a missing or
    unwritable parent directory, a directory in its place (one line naming the parameter)."""
    p = Path(path)
    where = f"node 'recorder': parameter '{parameter}' {path}"
    if suffix and p.suffix != suffix:
        raise ParameterError(f"{where}: must end in {suffix}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ParameterError(f"{where}: the directory {parent} does not exist; create it first")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ParameterError(f"{where}: the directory {parent} is not writable")
    if p.is_dir():
        raise ParameterError(f"{where}: is a directory")


def _python_values(names, values) -> Dict[str, object]:
    from rabbit_runtime.params import parameter_value
    out = {}
    for name, pv in zip(names, values):
        v = parameter_value(pv)
        if v is not None:      # unset (typed, no value) stays unset
            out[name] = v
    return out


class ParameterQuery:
    """Every parameter of the named nodes, through their standard parameter services
    (rcl_interfaces ListParameters + GetParameters), asked asynchronously and polled from a timer;
    done when every node answered, or after ``timeout_s`` with those that did."""

    def __init__(self, node, nodes, *, timeout_s: float = 15.0):
        from rcl_interfaces.srv import GetParameters, ListParameters
        self.node, self.nodes, self.timeout_s = node, tuple(nodes), timeout_s
        self.values: Dict[str, Dict[str, object]] = {}
        # relative: the nodes of the recorder's own namespace
        self._list = {n: node.create_client(ListParameters, f"{n}/list_parameters") for n in self.nodes}
        self._get = {n: node.create_client(GetParameters, f"{n}/get_parameters") for n in self.nodes}
        self._futures: Dict[str, tuple] = {}
        self._each: Dict[str, Dict[str, object]] = {}
        self._t0 = None
        self.done = False

    def poll(self, now: float) -> None:
        from rcl_interfaces.srv import GetParameters, ListParameters
        if self._t0 is None:
            self._t0 = now
        for n in self.nodes:
            if n in self.values:
                continue
            stage, fut, names = self._futures.get(n, (None, None, None))
            if stage is None and self._list[n].service_is_ready():
                self._futures[n] = ("list", self._list[n].call_async(ListParameters.Request()), None)
            elif stage == "list" and fut.done():
                names = [x for x in fut.result().result.names if x != "start_type_description_service"]
                self._futures[n] = ("get", self._get[n].call_async(GetParameters.Request(names=names)), names)
            elif stage == "get" and fut.done():
                values = fut.result().values
                if len(values) == len(names):
                    self.values[n] = _python_values(names, values)
                else:
                    # rclpy answers nothing when one of the names is declared but unset (typed, no value):
                    # ask for each alone, one at a time (a service's queue holds 10); unset ones stay unset
                    self._each[n] = {}
                    self._futures[n] = ("each", self._get[n].call_async(GetParameters.Request(names=[names[0]])),
                                        names)
            elif stage == "each" and fut.done():
                got = self._each[n]
                name = names[len(got)]
                got[name] = fut.result().values[0] if len(fut.result().values) == 1 else None
                if len(got) < len(names):
                    nxt = names[len(got)]
                    self._futures[n] = ("each", self._get[n].call_async(GetParameters.Request(names=[nxt])), names)
                else:
                    pairs = [(x, v) for x, v in got.items() if v is not None]
                    self.values[n] = _python_values([x for x, _ in pairs], [v for _, v in pairs])
        self.done = len(self.values) == len(self.nodes) or now - self._t0 > self.timeout_s


class RecorderNode(RabbitNode):
    SPEC = RECORDER

    def __init__(self, **kwargs):
        super().__init__(self.SPEC, **kwargs)
        p: RecorderConfig = self.config(RecorderConfig)
        if not p.output:
            raise ParameterError("node 'recorder': parameter 'output' (the .mcap file to write) is required")
        check_output_path(p.output, "output", suffix=".mcap")
        if p.counts_file:
            check_output_path(p.counts_file, "counts_file")
        self.counts_file = p.counts_file
        self.writer = BagWriter(p.output, compression=p.compression)
        self.namespace = self.get_namespace()
        if self.namespace != topics.DEFAULT_NAMESPACE:
            self.writer.add_metadata(NAMESPACE_METADATA, {"namespace": self.namespace})
        if p.metadata_file:
            for name, data in _read_metadata_file(p.metadata_file).items():
                self.writer.add_metadata(name, data)
        self._params_query = None
        if p.params_file:
            self.writer.add_metadata(PARAMS_METADATA, {"params_yaml": _read_text(p.params_file, "params_file")})
        else:   # recorded by hand: ask the control nodes for their parameters once they are up (verify needs them)
            self._params_query = ParameterQuery(self, CONTROL_NODES)
        self.reliable = self.lockstep
        self._subs: Dict[str, object] = {}
        self.max_batch = 0
        import rclpy
        # (the process's -r __node:= names it as this node, so it takes this node's use_sim_time: its time
        # source follows the graph's clock too)
        self._takes_node = rclpy.create_node(f"{self.get_name()}_takes", namespace=self.get_namespace(),
                                             context=self.context, start_parameter_services=False,
                                             enable_rosout=False, cli_args=with_graph_clock())
        self._takes = RawTakes(self._takes_node)   # the recorded topics, taken by the loop (take_all)
        clock = self.get_clock()
        rcl_clock = getattr(clock, "_Clock__clock", None)
        self._now_ns = rcl_clock.get_now if rcl_clock is not None else clock.now
        self.last_message_at = time.monotonic()
        from std_msgs.msg import UInt64
        self._per_cycle: list = []   # messages written on each per-cycle topic recorded (topics.PER_CYCLE)
        self._reported = 0
        self._progress_msg = UInt64()
        self._progress_pub = self.create_publisher(UInt64, topics.RECORDER_PROGRESS, 10)
        wanted = dict(topics.RECORDED)
        for t in p.topics or ():
            if not t:
                continue
            name, _, type_name = t.partition(":=")
            name = topics.local(name)   # a graph topic by its default-namespace name: this graph's
            wanted[name] = type_name or wanted.get(name, "")
        for name, type_name in wanted.items():
            if type_name:
                self._record(name, type_name)
        self.discover = p.discover
        self._ready_pub = self.create_publisher(String, READY_TOPIC, latched_qos())
        self._ready = False
        self._ready_at = (0.0, 0)   # CPU time and messages written when ready (the figures count from there)
        # Wall-clock timers: with use_sim_time the node's clock stands still until /clock flows,
        # and the bridge only starts once this recorder is ready.
        from rclpy.clock import Clock, ClockType
        steady = self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.1, self._check_ready, clock=steady)
        if self.discover:
            self.create_timer(1.0, self._discover, clock=steady)
        self.create_timer(0.5, self._flush, clock=steady)  # a quiet topic set still gets its chunk closed within 1 s

    def _qos(self, graph_name: str) -> QoSProfile:
        if graph_name in (topics.SIM_STATUS, topics.GAIT_COMMAND, topics.SIM_START, READY_TOPIC):
            return latched_qos()
        # deep queues: the recorder must never be the reason a sample is lost
        # (README, "Recording, replay, verification, reports": "No message lost")
        return control_qos(lockstep=self.reliable, depth=QUEUE_DEPTH)

    def _record(self, name: str, type_name: str) -> None:
        """Record ``name`` (relative: in this namespace), stored under its default-namespace name."""
        wire = self.resolve_topic_name(name)
        if wire in self._subs:
            return
        try:
            cls = message_class(type_name)
        except (ImportError, AttributeError, ValueError):
            self.get_logger().warning(f"topic {wire}: type {type_name!r} is not installed; not recorded")
            return
        stored = topics.unresolve(wire, self.namespace)
        graph = topics.local(stored)
        qos = self._qos(graph)
        self.writer.add_topic(stored, type_name, QosProfile.from_rclpy(qos))
        ch, append, now_ns, per_cycle = self.writer.channel(stored), self.writer.append, self._now_ns, self._per_cycle
        if graph in topics.PER_CYCLE:
            slot = len(per_cycle)
            per_cycle.append(0)

            def write(data, info) -> None:
                log_ns = now_ns().nanoseconds
                append(ch, data, log_ns, info.get("source_timestamp", log_ns))
                per_cycle[slot] += 1
        else:
            def write(data, info) -> None:
                log_ns = now_ns().nanoseconds
                append(ch, data, log_ns, info.get("source_timestamp", log_ns))
        self._subs[wire] = self._takes.add(cls, wire, qos, write)

    def take_all(self) -> int:
        """Take and write every message waiting on the recorded topics; how many."""
        n = self._takes.take_all()
        if n:
            self.last_message_at = time.monotonic()
            if n > self.max_batch:
                self.max_batch = n
            self._report_progress()
        return n

    def _report_progress(self, changed: bool = False) -> None:
        """The samples written on every per-cycle topic, to a lockstep bridge (module docstring): when
        they have grown by topics.PROGRESS_EVERY, or (``changed``) by anything since the last report."""
        done = min(self._per_cycle) if self._per_cycle else 0
        if done >= self._reported + topics.PROGRESS_EVERY or (changed and done > self._reported):
            self._progress_msg.data = done
            self._progress_pub.publish(self._progress_msg)
            self._reported = done

    def _discover(self) -> None:
        for name, types in self.get_topic_names_and_types():
            if name not in self._subs and len(types) == 1 and name != "/rosout" and not name.startswith("/parameter_events") \
                    and topics.in_namespace(name, self.namespace):   # another graph's topics are its own
                self._record(name, types[0])

    def _check_ready(self) -> None:
        if self._ready:
            return
        graph = [t for t in topics.RECORDED if t not in (topics.SIM_PUSH, topics.WALK_COMMAND, topics.GAIT_COMMAND,
                                                         topics.DIAGNOSTICS)]
        wire = [self.resolve_topic_name(t) for t in graph]
        missing = [t for t in wire if t in self._subs and self._subs[t].get_publisher_count() < 1]
        if not missing:
            self._ready = True
            self._ready_at = (time.process_time(), sum(self.writer.counts.values()))
            self._ready_pub.publish(String(data="ready"))
            if self._params_query is not None:
                self.create_timer(0.05, self._poll_params, clock=self._steady)
            self.get_logger().info(f"ready: recording {len(self._subs)} topics to {self.writer.path}")
        else:
            self.get_logger().info(f"waiting for publishers on {', '.join(missing)}", throttle_duration_sec=5.0)

    def _poll_params(self) -> None:
        q = self._params_query
        if q is None or q.done:
            return
        q.poll(time.monotonic())
        if q.done:
            from rabbit_control.graph.bringup import params_file_text
            self.writer.add_metadata(PARAMS_METADATA, {"params_yaml": params_file_text(q.values),
                                                       "source": "parameter services of the running nodes"})
            missing = [n for n in q.nodes if n not in q.values]
            self.get_logger().info(f"recorded the parameters of {', '.join(sorted(q.values)) or 'no node'}"
                                   + (f"; not found: {', '.join(missing)}" if missing else ""))

    def _flush(self) -> None:
        self.writer.flush_if_due(time.monotonic())
        self._report_progress(changed=True)

    def destroy_node(self):
        try:
            counts = dict(self.writer.counts)
            self.writer.close()
            if self.counts_file:
                cpu = time.process_time() - self._ready_at[0]
                n = sum(counts.values()) - self._ready_at[1]
                Path(self.counts_file).write_text(json.dumps(
                    {"recorded": counts, "recorder": {"cpu_s_since_ready": round(cpu, 3),
                                                      "cpu_per_message_us": round(cpu / n * 1e6, 2) if n else None,
                                                      "queue_depth": QUEUE_DEPTH,
                                                      "most_waiting_in_one_pass": self.max_batch,
                                                      "reliability": "reliable" if self.reliable else "best_effort"}},
                    indent=1) + "\n")
            self.get_logger().info(f"recorded {sum(counts.values())} messages on {len(counts)} topics")
        finally:
            self._takes_node.destroy_node()
            return super().destroy_node()


def main(args=None, *, drain_idle_s: float = 0.2, drain_max_s: float = 1.0) -> int:
    """Run the recorder; on SIGTERM or Ctrl-C drain first: keep writing what is still queued until
    nothing has arrived for ``drain_idle_s`` or ``drain_max_s`` has passed, then complete the file
    with everything received. The file is complete within ~``drain_max_s`` + the close of a SIGTERM
    even with the graph still publishing (issue 12: the drain used to wait up to 120 s for the
    traffic to stop); in lockstep the bridge's recorder window keeps the backlog a few hundred
    cycles deep, which drains in a fraction of that."""
    import signal
    import rclpy
    from rabbit_runtime.executor import tune_node, wants_help
    from rabbit_runtime.params import check_overrides
    from rabbit_runtime.settings import describe_spec
    argv = list(sys.argv if args is None else args)
    if wants_help(argv):
        print(describe_spec(RECORDER))
        return 0
    rclpy.init(args=argv)
    stop = {"at": None}

    def request_stop(*_):
        if stop["at"] is None:
            stop["at"] = time.monotonic()

    signal.signal(signal.SIGTERM, request_stop)
    signal.signal(signal.SIGINT, request_stop)
    node = None
    try:
        node = RecorderNode()
        check_overrides([node])
        tune_node(node)   # its declared realtime_priority / cpu_affinity (they were declared and ignored)
        from rclpy.experimental import EventsExecutor
        ex = EventsExecutor()
        ex.add_node(node)
        flush_if_due = node.writer.flush_if_due
        monotonic = time.monotonic
        while rclpy.ok():
            # the node's own events (/clock, timers) at most every 2 ms, then every waiting message
            ex.spin_once(timeout_sec=TAKE_PERIOD_S)
            ex.spin_once(timeout_sec=0)
            node.take_all()
            flush_if_due(monotonic())
            if stop["at"] is not None:
                now = time.monotonic()
                if now - node.last_message_at > drain_idle_s or now - stop["at"] > drain_max_s:
                    break
        return 0
    except RecordingError as exc:
        print(f"[recorder] error: {exc}", file=sys.stderr)
        return 2
    except ParameterError as exc:
        print(f"[recorder] error: {exc}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    raise SystemExit(main())
