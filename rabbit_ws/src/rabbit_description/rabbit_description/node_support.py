"""What every RABBIT node shell shares: typed parameters, QoS, cycle joins, diagnostics, main().

This is the only module of rabbit_description that imports rclpy; the cores of the
nodes never do. A shell is: declare parameters, build the core, convert messages to
and from it, publish.
"""
from __future__ import annotations

import dataclasses
import math
import sys
import traceback
from dataclasses import dataclass
from typing import Any, Callable, Dict, Iterable, Optional, Sequence

import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

from rabbit_description.errors import ParameterError, RabbitError

NS_PER_CYCLE = 1_500_000  # 1.5 ms


# ---- parameters --------------------------------------------------------------------
@dataclass(frozen=True)
class Param:
    """One node parameter: name, default (its type is the parameter's), description with unit, range."""

    name: str
    default: Any
    description: str
    minimum: Optional[float] = None
    maximum: Optional[float] = None
    choices: Optional[Sequence[str]] = None


def declare_parameters(node: Node, params: Iterable[Param]) -> Dict[str, Any]:
    """Declare every parameter once with type, description and range; return their values.

    Raises:
        ParameterError: a value is of the wrong type, out of range or not one of the
            choices; the message names the node and the parameter.
    """
    values: Dict[str, Any] = {}
    for p in params:
        desc = ParameterDescriptor(description=p.description)
        if isinstance(p.default, float) and (p.minimum is not None or p.maximum is not None):
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(p.minimum if p.minimum is not None else -sys.float_info.max),
                to_value=float(p.maximum if p.maximum is not None else sys.float_info.max), step=0.0)]
        elif isinstance(p.default, int) and not isinstance(p.default, bool) and (p.minimum is not None or p.maximum is not None):
            desc.integer_range = [IntegerRange(from_value=int(p.minimum if p.minimum is not None else -2**63),
                                               to_value=int(p.maximum if p.maximum is not None else 2**63 - 1), step=1)]
        if p.choices:
            desc.additional_constraints = "one of: " + ", ".join(p.choices)
        try:
            node.declare_parameter(p.name, p.default, desc)
            value = node.get_parameter(p.name).value
        except Exception as exc:  # rclpy raises InvalidParameterTypeException / InvalidParameterValueException
            raise ParameterError(f"node '{node.get_name()}': parameter '{p.name}': {exc}") from None
        if isinstance(p.default, float) and isinstance(value, int):
            value = float(value)
        if isinstance(p.default, list) and value is not None and not isinstance(value, (str, bytes)):
            value = [float(x) if isinstance(p.default[0], float) else x for x in value] if p.default else list(value)
        if type(value) is not type(p.default):
            raise ParameterError(f"node '{node.get_name()}': parameter '{p.name}' must be {type(p.default).__name__}, "
                                 f"got {value!r}")
        if isinstance(value, float) and not math.isfinite(value):
            raise ParameterError(f"node '{node.get_name()}': parameter '{p.name}' must be finite, got {value!r}")
        if p.minimum is not None and value < p.minimum or p.maximum is not None and value > p.maximum:
            raise ParameterError(f"node '{node.get_name()}': parameter '{p.name}' = {value!r} is outside "
                                 f"[{p.minimum}, {p.maximum}] ({p.description})")
        if p.choices and value not in p.choices:
            raise ParameterError(f"node '{node.get_name()}': parameter '{p.name}' = {value!r} is not one of "
                                 f"{', '.join(p.choices)}")
        values[p.name] = value
    return values


def config_from_parameters(node: Node, config_cls, prefix: str = "", overrides: Optional[Dict[str, Any]] = None):
    """Declare one parameter per field of a core's config dataclass and build the config.

    Field metadata is that of ``rabbit_control.control.validation.setting`` (unit, doc,
    lo, hi, choices); tuple-valued fields become list parameters. The core's own
    validation runs on construction, and its error names the field.
    """
    kwargs: Dict[str, Any] = {}
    plist = []
    defaults = config_cls()
    for f in dataclasses.fields(config_cls):
        if not f.init:
            continue
        default = getattr(defaults, f.name)
        if overrides and f.name in overrides:
            default = overrides[f.name]
        if isinstance(default, tuple):
            default = list(default)
        if default is None or isinstance(default, (dict, set)):
            continue
        md = f.metadata  # rabbit_control.control.validation.setting(): unit, doc, lo, hi, choices
        unit = md.get("unit")
        doc = md.get("doc", f.name) + (f" [{unit}]" if unit else "")
        scalar = not isinstance(default, list)
        plist.append(Param(prefix + f.name, default, doc, md.get("lo") if scalar else None,
                           md.get("hi") if scalar else None, md.get("choices")))
    values = declare_parameters(node, plist)
    for f in dataclasses.fields(config_cls):
        key = prefix + f.name
        if key in values:
            v = values[key]
            kwargs[f.name] = tuple(v) if isinstance(getattr(defaults, f.name), tuple) else v
    try:
        return config_cls(**kwargs)
    except (ValueError, TypeError, RabbitError) as exc:
        raise ParameterError(f"node '{node.get_name()}': {exc}") from None


# ---- QoS -----------------------------------------------------------------------------
def control_qos(reliable: bool = True, depth: Optional[int] = None) -> QoSProfile:
    """The 667 Hz path. Lockstep: reliable, with a deep history (2000 samples) so that a slower
    reader -- the walk monitor, the recorder -- catches up without losing a sample even when
    the machine starves it for a few seconds (a 100-step run loaded with a benchmark lost 16
    samples of /rabbit/sim/plant to the recorder with 500).
    Real time: best effort, depth 1: a late sample is worthless, retransmission only adds
    latency, and a reader that fell behind must act on the newest sample, not work through
    a queue of stale ones (with depth 10 an overloaded node answered 10 samples late)."""
    if depth is None:
        depth = 2000 if reliable else 1
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)


def latched_qos() -> QoSProfile:
    """Status and configuration topics: the last value reaches a late subscriber."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


# ---- cycles --------------------------------------------------------------------------
def stamp_to_ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def cycle_time(cycle: int):
    """(sec, nanosec) of sample ``cycle`` on the sim clock: exactly cycle * 1.5 ms."""
    ns = int(cycle) * NS_PER_CYCLE
    return ns // 1_000_000_000, ns % 1_000_000_000


def set_stamp(header, cycle: int) -> None:
    header.stamp.sec, header.stamp.nanosec = cycle_time(cycle)


def stamp_cycle(stamp) -> int:
    """The cycle of a sim-time stamp (JointState carries no cycle field)."""
    ns = stamp_to_ns(stamp)
    return (ns + NS_PER_CYCLE // 2) // NS_PER_CYCLE


class CycleJoin:
    """Collects the messages of one sensor cycle from several topics; fires when all are in.

    Deterministic in lockstep: a node acts on cycle k only when every input of cycle k
    is present, whatever the order DDS delivers them in. Older incomplete cycles are
    dropped (counted) when a newer one completes -- in real time a lost sample must not
    stall the loop.
    """

    def __init__(self, topics: Sequence[str], callback: Callable[[int, Dict[str, Any]], None], *, keep: int = 8):
        self.topics = tuple(topics)
        self.callback = callback
        self.keep = keep
        self.pending: Dict[int, Dict[str, Any]] = {}
        self.last_fired = -1
        self.dropped = 0

    def add(self, topic: str, cycle: int, msg: Any) -> None:
        if cycle <= self.last_fired:
            return
        slot = self.pending.setdefault(cycle, {})
        slot[topic] = msg
        if len(slot) == len(self.topics):
            del self.pending[cycle]
            for c in [c for c in self.pending if c < cycle]:
                del self.pending[c]
                self.dropped += 1
            self.last_fired = cycle
            self.callback(cycle, slot)
        elif len(self.pending) > self.keep:
            oldest = min(self.pending)
            del self.pending[oldest]
            self.dropped += 1


# ---- composed nodes: in-process delivery ------------------------------------------------------
class LocalBus:
    """In-process delivery of the control path's topics between nodes composed in one process.

    rclpy has no intra-process transport: between two nodes of one process every message is
    serialised, handed to the middleware, deserialised into a new Python object and
    dispatched by the executor -- most of a composed cycle's cost (README, Performance).
    With a bus, a node's subscription to one of ``topics`` is a direct call from the
    publishing node of the same process, with the published object. The middleware
    publication still happens, for every other subscriber (other processes, the recorder,
    monitors) -- but only when one is matched, and after the callback that received the
    cycle's input from the middleware has returned (the motor command, a plain publisher,
    is out by then: observers' copies are off the control path). The cycle joins make the
    result independent of delivery order, so the messages are those of the middleware path.
    A subscriber must not modify a message it receives, nor keep it past its cycle (the
    publisher reuses it).
    """

    def __init__(self, topics: Iterable[str]):
        self.topics = frozenset(topics)
        self._callbacks: Dict[str, list] = {t: [] for t in self.topics}
        self._depth = 0
        self._deferred: list = []

    def subscribe(self, topic: str, callback: Callable[[Any], None]) -> None:
        self._callbacks[topic].append(callback)

    def publisher(self, topic: str, middleware_publisher) -> "LocalPublisher":
        return LocalPublisher(self, middleware_publisher, self._callbacks[topic])

    def entry(self, callback: Callable[[Any], None]) -> Callable[[Any], None]:
        """Wrap a middleware callback of a node on the bus: the bus's middleware publications
        made while it runs go out when it returns."""
        def run(msg) -> None:
            self._depth += 1
            try:
                callback(msg)
            finally:
                self._depth -= 1
                if self._depth == 0:
                    self.flush()
        return run

    def flush(self) -> None:
        deferred, self._deferred = self._deferred, []
        for pub, msg in deferred:
            pub.publish(msg)


class LocalPublisher:
    """A publisher on a LocalBus topic: the in-process subscribers first, then -- deferred to the
    end of the middleware callback being served, and only when a subscriber is matched there
    (publishing to nobody still costs a serialisation and a history entry) -- the middleware."""

    def __init__(self, bus: LocalBus, publisher, callbacks: list):
        self.bus = bus
        self.publisher = publisher
        self.callbacks = callbacks   # the bus's list: subscribers created later are included

    def publish(self, msg) -> None:
        bus = self.bus
        bus._depth += 1
        try:
            for cb in self.callbacks:
                cb(msg)
        finally:
            bus._depth -= 1
        if self.publisher.get_subscription_count():
            bus._deferred.append((self.publisher, msg))
        if bus._depth == 0:
            bus.flush()


# ---- diagnostics ---------------------------------------------------------------------
class Diagnostics:
    """Counts rejected inputs and publishes a diagnostic_msgs/DiagnosticArray every ``every`` cycles.

    Driven by the node's own cycle callbacks (no timer), so lockstep runs stay deterministic.
    """

    def __init__(self, node: Node, every: int = 667):
        from diagnostic_msgs.msg import DiagnosticArray
        self.node = node
        self.every = every
        self.counters: Dict[str, int] = {}
        self.last_error = ""
        self.level = 0
        self.pub = node.create_publisher(DiagnosticArray, "/diagnostics", 10)

    def count(self, key: str, n: int = 1) -> None:
        self.counters[key] = self.counters.get(key, 0) + n

    def error(self, key: str, message: str, *, throttle_s: float = 1.0) -> None:
        """A rejected input: counted, kept as last_error, logged (throttled)."""
        self.count(key)
        self.last_error = message
        self.level = max(self.level, 1)
        self.node.get_logger().warning(message, throttle_duration_sec=throttle_s)

    def tick(self, cycle: int, stamp=None, extra: Optional[Dict[str, Any]] = None) -> None:
        if cycle % self.every:
            return
        self.publish(stamp, extra)

    def publish(self, stamp=None, extra: Optional[Dict[str, Any]] = None) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
        arr = DiagnosticArray()
        if stamp is not None:
            arr.header.stamp = stamp
        st = DiagnosticStatus(level=bytes([self.level]), name=self.node.get_fully_qualified_name(),
                              hardware_id="rabbit", message=self.last_error or "ok")
        items = dict(self.counters)
        if extra:
            items.update(extra)
        st.values = [KeyValue(key=k, value=str(v)) for k, v in sorted(items.items())]
        arr.status = [st]
        self.pub.publish(arr)


# ---- main ----------------------------------------------------------------------------
def spin_nodes(nodes: Sequence[Node], *, context=None, executor_kind: str = "single") -> None:
    """Spin nodes until shutdown with the executor and spin pattern measured best (README, Performance).

    ``events``: rclpy's EventsExecutor driven by a spin_once loop (its spin() hung in
    these wheels, DESIGN §7); ``single``: SingleThreadedExecutor.spin(). A node with a true
    ``drives_executor`` attribute (the real-time sim bridge) runs its own loop instead:
    ``node.drive(executor, context)`` until shutdown, the others' callbacks included.
    """
    if executor_kind == "events":
        from rclpy.experimental import EventsExecutor
        executor = EventsExecutor(context=context)
    else:
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
    for n in nodes:
        executor.add_node(n)
    try:
        ctx = context or rclpy.get_default_context()
        driver = next((n for n in nodes if getattr(n, "drives_executor", False)), None)
        if driver is not None:
            driver.drive(executor, ctx)
        elif executor_kind == "events":
            while ctx.ok():
                executor.spin_once(timeout_sec=0.1)
        else:
            executor.spin()
    finally:
        executor.shutdown(timeout_sec=1.0)


def share_time_source(nodes: Sequence[Node]) -> int:
    """Composed nodes on sim time: one /clock subscription drives every node's clock.

    rclpy gives each node its own TimeSource, hence its own /clock subscription: four
    composed nodes deserialise every /clock message four times (667 Hz in lockstep). Here
    the first node's TimeSource drives the others' clocks and theirs drop their
    subscriptions; every node's clock reads exactly what it read before. Only nodes whose
    use_sim_time equals the first node's are joined. Returns how many subscriptions were saved.
    """
    if len(nodes) < 2:
        return 0
    first = nodes[0]
    shared = getattr(first, "_time_source", None)
    sim = first.get_parameter("use_sim_time").value
    saved = 0
    for n in nodes[1:]:
        own = getattr(n, "_time_source", None)
        if shared is None or own is None or n.get_parameter("use_sim_time").value != sim or not sim:
            continue
        own.detach_node()            # its /clock subscription goes
        shared.attach_clock(n.get_clock())
        saved += 1
    return saved


def tune_process(*, cpu_affinity: Sequence[int] = (), realtime_priority: int = 0, freeze_gc: bool = True) -> Dict[str, str]:
    """Hot-path hygiene for a process of the 667 Hz path, applied once after start-up.

    ``freeze_gc``: a full collection, then ``gc.freeze()``: every object built during
    start-up (nodes, models, gait tables) moves to the permanent generation, so the
    collections the cycle's small allocations still trigger only look at young objects.
    ``cpu_affinity``: pin the process to these CPUs (empty = leave it). ``realtime_priority``
    (1..99): SCHED_FIFO at that priority (0 = leave the normal scheduler). The OS may refuse
    either (no CAP_SYS_NICE, a container's CPU set): the process then carries on as it is,
    and the returned outcome -- one line per setting, also fit for a log -- says so.
    """
    import gc
    import os
    outcome: Dict[str, str] = {}
    # Linux applies both per thread: every thread of the process (the middleware's receive and
    # event threads too, created before this call) gets them.
    try:
        threads = [int(t) for t in os.listdir("/proc/self/task")]
    except OSError:
        threads = [0]
    if cpu_affinity:
        try:
            for tid in threads:
                os.sched_setaffinity(tid, set(int(c) for c in cpu_affinity))
            outcome["cpu_affinity"] = (f"{len(threads)} threads pinned to CPUs "
                                       + ",".join(str(c) for c in sorted(os.sched_getaffinity(0))))
        except (OSError, ValueError, AttributeError) as exc:
            outcome["cpu_affinity"] = f"not applied ({exc}); running on every CPU"
    if realtime_priority > 0:
        try:
            for tid in threads:
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(int(realtime_priority)))
            outcome["realtime_priority"] = f"{len(threads)} threads SCHED_FIFO priority {int(realtime_priority)}"
        except (OSError, ValueError, AttributeError) as exc:
            outcome["realtime_priority"] = f"not applied ({exc}); normal scheduling"
    if freeze_gc:
        gc.collect()
        gc.freeze()
        outcome["gc"] = f"frozen after start-up ({gc.get_freeze_count()} objects)"
    return outcome


def _tune_from_parameters(node: Node) -> None:
    affinity = [int(c) for c in node.get_parameter("cpu_affinity").value if int(c) >= 0]
    outcome = tune_process(cpu_affinity=affinity, realtime_priority=node.get_parameter("realtime_priority").value)
    node.get_logger().info("process: " + "; ".join(f"{k} {v}" for k, v in outcome.items()))


def run_nodes(factory: Callable[[], Sequence[Node]], args: Optional[Sequence[str]] = None, *,
              name: str = "rabbit") -> int:
    """``main()`` of an executable holding one or several nodes (composed: one process, one executor).

    init, build, tune the process (tune_process, from the first node's common parameters),
    spin, clean shutdown; errors as one clear line. SIGTERM (sent by `rabbit walk` and
    launch) ends the spin like Ctrl-C.
    """
    import signal
    from rclpy.executors import ExternalShutdownException
    rclpy.init(args=args)
    nodes: Sequence[Node] = []
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    try:
        nodes = factory()
        executor_kind = "single"
        if nodes and nodes[0].has_parameter("executor"):
            executor_kind = nodes[0].get_parameter("executor").value
        if nodes and nodes[0].has_parameter("realtime_priority"):
            _tune_from_parameters(nodes[0])
        spin_nodes(nodes, executor_kind=executor_kind)
        return 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    except RabbitError as exc:
        print(f"[{nodes[0].get_name() if len(nodes) == 1 else name}] error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - a bug: show it, exit non-zero
        if not rclpy.ok() and "context is invalid" in str(exc):
            return 0  # a callback was cut short by the shutdown itself (SIGTERM mid-publish)
        traceback.print_exc()
        return 1
    finally:
        for node in nodes:
            try:
                node.destroy_node()
            except Exception:  # noqa: BLE001
                pass
        rclpy.try_shutdown()


def run_node(factory: Callable[..., Node], args: Optional[Sequence[str]] = None) -> int:
    """``main()`` of a node executable: init, build, tune, spin, clean shutdown; errors as one clear line."""
    return run_nodes(lambda: [factory()], args)


class RabbitNode(Node):
    """Base of every RABBIT node shell: the common parameters, QoS, diagnostics, robot parameters.

    Common parameters: ``robot_parameters`` (path of the parameter file; empty = the
    installed one), ``reliable`` (control-path QoS: true in lockstep, false = best
    effort for real time), ``executor`` ("single" or "events", used by run_node/run_nodes),
    ``cpu_affinity`` and ``realtime_priority`` (tune_process, applied by run_nodes).
    ``bus`` (a LocalBus): composed nodes deliver the bus's topics to each other in-process
    (``subscribe`` / ``advertise``).
    ``**kwargs`` (context, namespace, parameter_overrides, cli_args) go to rclpy's Node,
    so several shells can be composed in one process.
    """

    def __init__(self, name: str, *, bus: Optional[LocalBus] = None, **kwargs):
        kwargs.setdefault("automatically_declare_parameters_from_overrides", False)
        super().__init__(name, **kwargs)
        self.bus = bus
        common = declare_parameters(self, [
            Param("robot_parameters", "", "path of RABBIT's parameter file; empty = the installed config/rabbit_parameters.yaml"),
            Param("reliable", True, "control-path QoS reliability: true (lockstep) or false (best effort, real time)"),
            Param("executor", "single", "executor when run alone", choices=("single", "events")),
            Param("cpu_affinity", [-1], "CPUs to pin this node's process to, applied once after start-up "
                  "([-1] = no pinning; refused by the OS = a logged notice)"),
            Param("realtime_priority", 0, "SCHED_FIFO priority of this node's process (1..99; 0 = normal "
                  "scheduling; refused by the OS = a logged notice)", 0, 99),
        ])
        from rabbit_description.parameters import load_parameters
        self.robot_parameters = load_parameters(common["robot_parameters"] or None)
        self.lockstep = common["reliable"]   # reliable control path = the lockstep graph
        self.qos = control_qos(reliable=self.lockstep)
        self.diag = Diagnostics(self)

    def subscribe(self, msg_type, topic: str, callback: Callable[[Any], None], qos=None):
        """A control-path subscription: through the middleware, or -- composed on a LocalBus that
        carries ``topic`` -- a direct call from the publishing node of this process."""
        if self.bus is not None and topic in self.bus.topics:
            self.bus.subscribe(topic, callback)
            return None
        if self.bus is not None:
            callback = self.bus.entry(callback)
        return self.create_subscription(msg_type, topic, callback, self.qos if qos is None else qos)

    def advertise(self, msg_type, topic: str, qos=None):
        """A control-path publisher: the middleware's, plus the in-process subscribers of a LocalBus."""
        pub = self.create_publisher(msg_type, topic, self.qos if qos is None else qos)
        if self.bus is not None and topic in self.bus.topics:
            return self.bus.publisher(topic, pub)
        return pub
