"""The base of every RABBIT node shell.

A shell is: declare the node's spec (its config classes, as parameters), build the core,
convert messages to and from it, publish. ``RabbitNode`` declares the common parameters
(:class:`~rabbit_runtime.common.NodeCommonConfig`) with the node's own, loads the robot's
parameter file, and gives the node its cycle clock, control QoS and diagnostics.
"""
from __future__ import annotations

from typing import Any, Callable, Dict, List, Optional, Sequence

from rclpy.node import Node

from rabbit_runtime import topics
from rabbit_runtime.bus import LocalBus
from rabbit_runtime.common import NodeCommonConfig
from rabbit_runtime.cycles import CycleClock
from rabbit_runtime.diagnostics import Diagnostics
from rabbit_runtime.lean import RecordPublisher, SampleClock, codec_of, decoding
from rabbit_runtime.params import declare_spec
from rabbit_runtime.qos import control_qos, control_reader_qos, lockstep_readers_reliable
from rabbit_runtime.settings import NodeSpec


def with_graph_clock(cli_args: Optional[Sequence[str]] = None) -> List[str]:
    """A node's own ``cli_args`` plus the remap of rclpy's /clock to the graph's clock
    (topics.CLOCK_REMAP), in one ``--ros-args`` section."""
    args = list(cli_args or [])
    if "--ros-args" not in args:
        args.append("--ros-args")
    return args + list(topics.CLOCK_REMAP)


class RabbitNode(Node):
    """Base of every RABBIT node shell.

    ``spec`` lists the node's config classes (``rabbit_runtime.common.node_spec``); each is
    declared as parameters and built: ``self.config(Cls)``. ``bus`` (a LocalBus): composed
    nodes deliver the bus's topics to each other in-process (``subscribe`` / ``advertise``).
    ``**kwargs`` (context, namespace, parameter_overrides, cli_args) go to rclpy's Node, so
    several shells can be composed in one process. Topic names are the graph's relative ones
    (rabbit_runtime.topics), resolved in the node's namespace; rclpy's /clock is remapped to the
    graph's clock (topics.CLOCK_REMAP: node-local, so it applies under any ``__ns``).
    """

    SPEC: Optional[NodeSpec] = None

    def __init__(self, spec: NodeSpec, *, bus: Optional[LocalBus] = None, **kwargs):
        kwargs.setdefault("automatically_declare_parameters_from_overrides", False)
        kwargs["cli_args"] = with_graph_clock(kwargs.get("cli_args"))
        super().__init__(spec.node, **kwargs)
        self.bus = bus
        self._bus_names: Optional[frozenset] = None
        self._resolved_names: Dict[str, str] = {}
        self.spec = spec
        self._configs: Dict[type, Any] = declare_spec(self, spec)
        self.common: NodeCommonConfig = self._configs[NodeCommonConfig]
        from rabbit_description.parameters import load_parameters
        self.robot_parameters = load_parameters(self.common.robot_parameters)
        self.cycles = CycleClock.from_parameters(self.robot_parameters)
        self.lockstep = self.common.lockstep
        self.qos = control_qos(lockstep=self.lockstep)     # its control-path publishers
        # its control-path subscriptions: best effort in lockstep on one host (rabbit_runtime.qos)
        self.reader_qos = control_reader_qos(self.lockstep, lockstep_readers_reliable(self.common.lockstep_readers))
        self.diag = Diagnostics(self, every=max(1, int(round(1.0 / self.cycles.period_s))))
        # sim time from the samples' stamps, not a /clock subscription (lean.SampleClock; set by
        # lean.follow_samples when the process spins, shared by composed nodes)
        self.sample_clock: Optional[SampleClock] = None
        self._record_publishers: List[RecordPublisher] = []

    def name_of(self, topic: str) -> str:
        """``topic`` resolved as this node resolves it (namespace, remapping): the name its reports give."""
        got = self._resolved_names.get(topic)
        if got is None:
            got = self._resolved_names[topic] = self.resolve_topic_name(topic)
        return got

    def bus_topic(self, topic: str) -> Optional[str]:
        """The name ``topic`` is delivered under on this node's LocalBus -- its resolved name (the
        node's namespace and remapping applied) -- or None: not composed, or not a bus topic
        here (e.g. remapped away from the name the bus's other nodes use)."""
        if self.bus is None:
            return None
        if self._bus_names is None:
            self._bus_names = frozenset(self.resolve_topic_name(t) for t in self.bus.topics)
        name = self.resolve_topic_name(topic)
        return name if name in self._bus_names else None

    def config(self, cls: type) -> Any:
        """The config object of one of the spec's classes, as declared."""
        return self._configs[cls]

    def subscribe(self, msg_type, topic: str, callback: Callable[[Any], None], qos=None):
        """A control-path subscription: through the middleware, or -- composed on a LocalBus that
        carries ``topic`` -- a direct call from the publishing node of this process."""
        key = self.bus_topic(topic)
        if key is not None:
            self.bus.subscribe(key, callback)
            return None
        if self.bus is not None:
            callback = self.bus.entry(callback)
        return self.create_subscription(msg_type, topic, callback, self.reader_qos if qos is None else qos)

    # ---- the lean hot path (rabbit_runtime.lean): raw CDR <-> codec records -------------------------
    def subscribe_records(self, msg_type, topic: str, callback: Callable[[tuple], None], qos=None):
        """A control-path subscription delivering codec records (``rabbit_runtime.lean``): a raw
        subscription decoded by the codec (a refused buffer is reported on /diagnostics with the
        topic, offset and cycle, and dropped) or -- composed on a LocalBus that carries ``topic`` --
        the publishing node's record itself."""
        key = self.bus_topic(topic)
        if key is not None:
            self.bus.subscribe(key, callback)
            return None
        on_raw = decoding(codec_of(msg_type), self.resolve_topic_name(topic), callback, self.diag)
        if self.bus is not None:
            on_raw = self.bus.entry(on_raw)
        return self.create_subscription(msg_type, topic, on_raw, self.reader_qos if qos is None else qos, raw=True)

    def advertise_records(self, msg_type, topic: str, qos=None):
        """A control-path publisher of codec records: ``publish(record)`` sends the record's CDR bytes
        (encoded only when a middleware subscriber is matched, for a LocalBus topic)."""
        pub = RecordPublisher(self.create_publisher(msg_type, topic, self.qos if qos is None else qos),
                              codec_of(msg_type))
        self._record_publishers.append(pub)
        key = self.bus_topic(topic)
        if key is not None:
            return self.bus.publisher(key, pub)
        return pub

    def publication_counts(self) -> Dict[str, int]:
        """Messages published so far on each control-path topic this node advertises, by resolved name
        (what reached the middleware: a LocalBus topic nobody outside subscribed to counts 0)."""
        return {p.publisher.topic_name: p.published for p in self._record_publishers}

    def write_publication_counts(self) -> None:
        """``publication_counts()`` to the ``publication_counts_file`` parameter's path, if set (at exit)."""
        path = self.common.publication_counts_file
        if not path:
            return
        import json
        from pathlib import Path
        out = Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(out.name + ".tmp")
        tmp.write_text(json.dumps({"node": self.get_fully_qualified_name(), "published": self.publication_counts()},
                                  indent=1) + "\n")
        tmp.replace(out)

    def sample_time(self, sec: int, nanosec: int) -> None:
        """The node acts on a sample stamped (sec, nanosec): its sim-time clock reads that (SampleClock)."""
        sc = self.sample_clock
        if sc is not None:
            sc.advance(sec, nanosec)

    def follow_window(self, supervisor) -> None:
        """A Supervisor's window asks for the graph's clock only off the fast path (a first cycle that
        is not 0, a cycle ahead of the loop): then the SampleClock also takes the next /clock, so a late
        joiner or a real gap is confirmed by the bridge's clock as before."""
        window = supervisor.window
        read = window.clock_cycle

        def clock_cycle():
            sc = self.sample_clock
            if sc is not None:
                sc.listen()
            return read()
        window.clock_cycle = clock_cycle

    def advertise(self, msg_type, topic: str, qos=None):
        """A control-path publisher: the middleware's, plus the in-process subscribers of a LocalBus."""
        pub = self.create_publisher(msg_type, topic, self.qos if qos is None else qos)
        key = self.bus_topic(topic)
        if key is not None:
            return self.bus.publisher(key, pub)
        return pub
