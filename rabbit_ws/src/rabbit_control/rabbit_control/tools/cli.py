"""``rabbit topic|node|param|cmd``: what ros2cli's verbs do, on any graph, with or without ros2cli.

    rabbit topic list                         every topic and its type(s)
    rabbit topic echo TOPIC [--once|-n N] [--field a.b]   decoded messages (YAML), '---' between them
    rabbit topic hz TOPIC [--window N]        receive rate over the last N messages, once a second
    rabbit node list                          every node's fully qualified name
    rabbit param list NODE                    parameter names
    rabbit param get NODE NAME                type, value and description (with the unit)
    rabbit param set NODE NAME VALUE          VALUE in YAML, as `-p NAME:=VALUE`
    rabbit cmd start | stop                   std_msgs/String on /rabbit/cmd/walk (reliable, depth 10)
    rabbit cmd push FORCE DURATION            rabbit_msgs/Push on /rabbit/sim/push (forward force [N], [s])
    rabbit cmd gait NAME                      the SwitchGait service /rabbit/hzd/switch_gait

``--namespace NS`` (every verb): the graph of namespace NS (`rabbit walk --namespace NS`, or nodes
started with ``-r __ns:=NS``): ``cmd`` addresses NS's topics and service (/NS/rabbit/cmd/walk, ...);
a relative TOPIC or NODE of ``topic``/``param`` is taken in NS (``rabbit topic echo rabbit/phase
--namespace /robot1`` is /robot1/rabbit/phase); ``list`` still lists the whole domain.

Every verb joins the ROS domain of ROS_DOMAIN_ID with the DDS settings the graph itself
uses (rabbit_runtime.network.local_graph_environment: the loopback Fast DDS profile unless
RABBIT_DDS_PROFILE=off or FASTRTPS_DEFAULT_PROFILES_FILE is set). ``echo`` and ``hz``
subscribe with a QoS compatible with the topic's publishers, read from their offered QoS
(control topics: lockstep reliable, real time best effort; latched topics: transient
local). An error (no such node, topic or service, a timeout, a refused value) is one line
``rabbit: error: ...`` and exit status 2; a refused parameter or gait switch exits 1.
"""
from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
import time
from typing import Any, List, Optional

from rabbit_description.errors import RabbitError

DEFAULT_TIMEOUT_S = 10.0


class GraphToolError(RabbitError):
    """A node, topic or service is absent, or the graph did not answer in time."""


# --------------------------------------------------------------------------------------- session

# A fresh participant here learns the whole graph in 2.3-3.0 s under a running lockstep graph (5 probes:
# the first nodes in 0.1 s, the rest at the next round of announcements), hence 3 s, and on while it changes.
SPIN_TIME_S = 3.0
SPIN_TIME_HELP = ("seconds of discovery at least (default 3); then on until the graph has been still for 0.5 s "
                  "(5 s more at most)")


class Session:
    """One short-lived rclpy node on the graph's domain, with the graph's DDS settings."""

    def __init__(self, timeout_s: float = DEFAULT_TIMEOUT_S, namespace: str = "/") -> None:
        from rabbit_runtime.network import local_graph_environment
        env = local_graph_environment()
        for k in ("FASTRTPS_DEFAULT_PROFILES_FILE", "ROS_AUTOMATIC_DISCOVERY_RANGE"):
            if k in env:
                os.environ[k] = env[k]
        import rclpy
        self.rclpy = rclpy
        self.timeout_s = timeout_s
        self.context = rclpy.Context()
        rclpy.init(context=self.context, args=["--ros-args", "--log-level", "warn"])
        from rabbit_runtime.topics import namespace_of
        try:
            namespace = namespace_of(namespace)
        except ValueError as exc:
            raise GraphToolError(f"--namespace: {exc}") from None
        # in the graph's namespace: the graph's relative names (rabbit_runtime.topics) resolve to its topics
        self.node = rclpy.create_node(f"rabbit_cli_{os.getpid()}", namespace=namespace, context=self.context,
                                      start_parameter_services=False, enable_rosout=False)
        from rclpy.executors import SingleThreadedExecutor
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    @property
    def domain(self) -> str:
        return os.environ.get("ROS_DOMAIN_ID", "0") or "0"

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))

    def discover(self, seconds: float, snapshot, *, quiet_s: float = 0.5, longest_s: float = 5.0):
        """Spin ``seconds``, then on while ``snapshot()`` still changes (a fresh participant learns the
        nodes before their endpoints, and on a loaded machine that takes longer than any fixed spin),
        until it has been still for ``quiet_s`` or ``longest_s`` more have passed; return the last."""
        self.spin(seconds)
        last, still_since, end = snapshot(), time.monotonic(), time.monotonic() + longest_s
        while time.monotonic() < end and time.monotonic() - still_since < quiet_s:
            self.spin(0.05)
            now = snapshot()
            if now != last:
                last, still_since = now, time.monotonic()
        return last

    def wait_for(self, what: str, predicate, timeout_s: Optional[float] = None):
        """Spin until ``predicate()`` is truthy (returned) or raise GraphToolError after the timeout."""
        timeout_s = self.timeout_s if timeout_s is None else timeout_s
        end = time.monotonic() + timeout_s
        while True:
            got = predicate()
            if got:
                return got
            if time.monotonic() >= end:
                raise GraphToolError(f"{what} in ROS domain {self.domain} after {timeout_s:g} s")
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        try:
            self.executor.shutdown(timeout_sec=0.5)
            self.node.destroy_node()
        finally:
            if self.context.ok():
                self.rclpy.shutdown(context=self.context)

    def __enter__(self) -> "Session":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- graph queries
    def topics(self) -> dict:
        return {n: list(t) for n, t in self.node.get_topic_names_and_types()}

    def nodes(self) -> List[str]:
        me = self.node.get_name()
        out = []
        for name, ns in self.node.get_node_names_and_namespaces():
            if name == me:
                continue
            out.append((ns.rstrip("/") + "/" + name) if ns != "/" else "/" + name)
        return sorted(set(out))

    def name(self, topic: str) -> str:
        """``topic`` as this session's node resolves it: absolute as given, relative in the namespace."""
        try:
            return self.node.resolve_topic_name(topic)
        except Exception as exc:  # noqa: BLE001 - rclpy's InvalidTopicNameException and kin
            raise GraphToolError(f"not a valid topic name: {topic!r} ({str(exc).splitlines()[0]})") from None

    def topic_type(self, topic: str) -> str:
        def found():
            return self.topics().get(topic) and self.node.get_publishers_info_by_topic(topic)
        self.wait_for(f"no publisher of topic {topic}", found)
        types = self.topics()[topic]
        if len(types) != 1:
            raise GraphToolError(f"topic {topic} has more than one type: {', '.join(types)}")
        return types[0]

    def find_node(self, name: str) -> str:
        from rabbit_runtime.topics import resolve
        fq = resolve(name, self.node.get_namespace())   # a node's full name: the same rule as a topic's
        self.wait_for(f"no node {fq}", lambda: fq in self.nodes())
        return fq


def message_class(type_name: str):
    """The Python class of 'pkg/msg/Type' (or 'pkg/srv/Type')."""
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3:
        raise GraphToolError(f"not a ROS interface type: {type_name!r}")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])
    except (ImportError, AttributeError):
        raise GraphToolError(f"interface {type_name} is not installed here (build the workspace, source env.sh)") from None


def subscription_qos(publishers) -> Any:
    """A QoS that matches every publisher in ``publishers`` (their offered QoS): best effort if any
    offers best effort, transient local if all offer it, keep last 100."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    offered = [p.qos_profile for p in publishers]
    best_effort = any(q.reliability == ReliabilityPolicy.BEST_EFFORT for q in offered)
    latched = bool(offered) and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                      reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


# --------------------------------------------------------------------------------------- messages

def to_plain(value: Any) -> Any:
    """A message (or field value) as plain Python: dicts in field order, lists, numbers, strings."""
    if hasattr(value, "get_fields_and_field_types"):
        return {f: to_plain(getattr(value, f)) for f in value.get_fields_and_field_types()}
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, (list, tuple)) or type(value).__name__ in ("array", "ndarray"):
        return [to_plain(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        return value.item()
    return value


def select_field(msg: Any, path: Optional[str]) -> Any:
    if not path:
        return msg
    value = msg
    for part in path.split("."):
        if not hasattr(value, part):
            fields = list(value.get_fields_and_field_types()) if hasattr(value, "get_fields_and_field_types") else []
            raise GraphToolError(f"--field {path}: no field '{part}'" + (f" (fields: {', '.join(fields)})" if fields else ""))
        value = getattr(value, part)
    return value


def yaml_text(value: Any) -> str:
    import yaml
    plain = to_plain(value)
    if not isinstance(plain, (dict, list)):
        return yaml.safe_dump(plain, default_flow_style=True, width=10**6).strip().removesuffix("...").strip()
    return yaml.safe_dump(plain, sort_keys=False, default_flow_style=False, width=10**6).rstrip()


# --------------------------------------------------------------------------------------- verbs

def topic_list(args) -> int:
    with _session(args) as s:
        for name, types in sorted(s.discover(args.spin_time, s.topics).items()):
            print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def topic_echo(args) -> int:
    limit = 1 if args.once else args.count
    with _session(args) as s:
        args.topic = s.name(args.topic)
        type_name = s.topic_type(args.topic)
        cls = message_class(type_name)
        qos = subscription_qos(s.node.get_publishers_info_by_topic(args.topic))
        seen = [0]

        def on_msg(msg) -> None:
            if limit is not None and seen[0] >= limit:
                return
            seen[0] += 1
            print(yaml_text(select_field(msg, args.field)))
            print("---", flush=True)

        if args.field:  # an unknown field is an error before anything is printed
            select_field(cls(), args.field)
        s.node.create_subscription(cls, args.topic, on_msg, qos)
        deadline = None if args.wait is None else time.monotonic() + args.wait
        while limit is None or seen[0] < limit:
            s.executor.spin_once(timeout_sec=0.1)
            if deadline is not None and time.monotonic() > deadline:
                raise GraphToolError(f"topic {args.topic}: {seen[0]} of {limit} message(s) within {args.wait:g} s")
    return 0


def topic_hz(args) -> int:
    with _session(args) as s:
        args.topic = s.name(args.topic)
        type_name = s.topic_type(args.topic)
        cls = message_class(type_name)
        qos = subscription_qos(s.node.get_publishers_info_by_topic(args.topic))
        stamps: List[float] = []
        s.node.create_subscription(cls, args.topic, lambda _m: stamps.append(time.monotonic()), qos)
        t_end = None if args.duration is None else time.monotonic() + args.duration
        t_print = time.monotonic() + 1.0
        reports = 0
        while t_end is None or time.monotonic() < t_end:
            s.executor.spin_once(timeout_sec=0.05)
            if time.monotonic() >= t_print:
                t_print += 1.0
                win = stamps[-(args.window + 1):]
                if len(win) < 2:
                    print(f"no new messages on {args.topic}" if not stamps else f"{args.topic}: one message so far",
                          flush=True)
                    continue
                dt = [b - a for a, b in zip(win, win[1:])]
                mean = sum(dt) / len(dt)
                std = math.sqrt(sum((d - mean) ** 2 for d in dt) / len(dt))
                print(f"average rate: {1.0 / mean:.3f} Hz\n\tmin: {min(dt):.6f}s max: {max(dt):.6f}s "
                      f"std dev: {std:.6f}s window: {len(dt)}", flush=True)
                reports += 1
                del stamps[:-(args.window + 1)]
        if reports == 0:
            raise GraphToolError(f"topic {args.topic}: fewer than two messages in {args.duration:g} s")
    return 0


def node_list(args) -> int:
    with _session(args) as s:
        for n in s.discover(args.spin_time, s.nodes):
            print(n)
    return 0


def _call(s: Session, srv_type, name: str, request):
    client = s.node.create_client(srv_type, name)
    s.wait_for(f"service {name} not available", client.service_is_ready)
    future = client.call_async(request)
    s.wait_for(f"service {name}: no answer", future.done)
    if future.exception() is not None:
        raise GraphToolError(f"service {name}: {future.exception()}")
    return future.result()


PARAM_TYPES = {0: "not set", 1: "bool", 2: "integer", 3: "double", 4: "string", 5: "byte array",
               6: "bool array", 7: "integer array", 8: "double array", 9: "string array"}


def make_parameter_value(text: str, type_id: int):
    """VALUE (YAML) as a ParameterValue of the declared type ``type_id`` (an int given for a double is a double)."""
    import yaml
    from rcl_interfaces.msg import ParameterValue
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        value = text
    pv = ParameterValue()
    want = PARAM_TYPES.get(type_id, "not set")
    try:
        if type_id == 1 and isinstance(value, bool):
            pv.type, pv.bool_value = 1, value
        elif type_id == 2 and isinstance(value, int) and not isinstance(value, bool):
            pv.type, pv.integer_value = 2, value
        elif type_id == 3 and isinstance(value, (int, float)) and not isinstance(value, bool):
            pv.type, pv.double_value = 3, float(value)
        elif type_id == 4:
            pv.type, pv.string_value = 4, text if not isinstance(value, str) else value
        elif type_id == 8 and isinstance(value, list):
            pv.type, pv.double_array_value = 8, [float(v) for v in value]
        elif type_id == 7 and isinstance(value, list):
            pv.type, pv.integer_array_value = 7, [int(v) for v in value]
        elif type_id == 9 and isinstance(value, list):
            pv.type, pv.string_array_value = 9, [str(v) for v in value]
        elif type_id == 6 and isinstance(value, list):
            pv.type, pv.bool_array_value = 6, [bool(v) for v in value]
        else:
            raise TypeError
    except (TypeError, ValueError):
        raise GraphToolError(f"value {text!r} is not a {want}") from None
    return pv


def _describe(s: Session, fq: str, names: List[str]):
    from rcl_interfaces.srv import DescribeParameters
    return _call(s, DescribeParameters, f"{fq}/describe_parameters", DescribeParameters.Request(names=names)).descriptors


def param_list(args) -> int:
    from rcl_interfaces.srv import ListParameters
    with _session(args) as s:
        fq = s.find_node(args.node)
        res = _call(s, ListParameters, f"{fq}/list_parameters", ListParameters.Request())
        for n in sorted(res.result.names):
            print(n)
    return 0


def param_get(args) -> int:
    from rcl_interfaces.srv import GetParameters
    with _session(args) as s:
        fq = s.find_node(args.node)
        d = _describe(s, fq, [args.name])
        if not d or d[0].type == 0 and not d[0].name:
            raise GraphToolError(f"node {fq} has no parameter '{args.name}'")
        res = _call(s, GetParameters, f"{fq}/get_parameters", GetParameters.Request(names=[args.name]))
        pv = res.values[0] if res.values else None
        if pv is None or (pv.type == 0 and d[0].type == 0):
            raise GraphToolError(f"node {fq} has no parameter '{args.name}'")
        from rabbit_runtime.params import parameter_value
        value = parameter_value(pv)
        kind = PARAM_TYPES.get(d[0].type or pv.type, str(pv.type))
        shown = "(unset)" if pv.type == 0 else yaml_text(value)
        print(f"{args.name}: {kind} {shown}")
        if d[0].description:
            print(f"  {d[0].description}")
        if d[0].additional_constraints:
            print(f"  {d[0].additional_constraints}")
        for r in list(d[0].floating_point_range) + list(d[0].integer_range):
            print(f"  range [{r.from_value:g}, {r.to_value:g}]")
    return 0


def param_set(args) -> int:
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters
    with _session(args) as s:
        fq = s.find_node(args.node)
        d = _describe(s, fq, [args.name])
        if not d or not d[0].name:
            raise GraphToolError(f"node {fq} has no parameter '{args.name}'")
        if d[0].read_only:
            raise GraphToolError(f"parameter '{args.name}' of {fq} is read-only")
        pv = make_parameter_value(args.value, d[0].type)
        res = _call(s, SetParameters, f"{fq}/set_parameters",
                    SetParameters.Request(parameters=[Parameter(name=args.name, value=pv)]))
        r = res.results[0]
        if not r.successful:
            print(f"rabbit: {fq} refused {args.name}={args.value}: {r.reason or 'no reason given'}", file=sys.stderr)
            return 1
        print(f"Set parameter {args.name} of {fq} to {args.value}")
    return 0


def _publish_once(s: Session, *messages) -> None:
    """Publish each ``(msg_type, topic, msg)`` once, back to back, when all have a reader."""
    from rabbit_runtime.qos import command_qos
    pubs = [(s.node.create_publisher(t, topic, command_qos()), topic, msg) for t, topic, msg in messages]
    for pub, topic, _ in pubs:
        s.wait_for(f"nobody subscribes to {topic}", lambda pub=pub: pub.get_subscription_count() > 0)
    s.spin(0.3)  # let every matched reader's endpoint settle (reliable, volatile: late matches miss it)
    for pub, _, msg in pubs:
        pub.publish(msg)
    from rclpy.duration import Duration
    for pub, topic, _ in pubs:
        if not pub.wait_for_all_acked(Duration(seconds=s.timeout_s)):
            raise GraphToolError(f"{topic}: the message was not acknowledged within {s.timeout_s:g} s")


def _push_message(s: Session, force: float, duration: float, vertical: float = 0.0):
    from rabbit_msgs.msg import Push
    if not (math.isfinite(force) and math.isfinite(vertical) and math.isfinite(duration) and duration > 0):
        raise GraphToolError("push: FORCE must be finite and DURATION finite and > 0 s")
    msg = Push()
    msg.force.x, msg.force.z, msg.duration = float(force), float(vertical), float(duration)
    msg.header.stamp = s.node.get_clock().now().to_msg()
    return msg


def cmd_walk(args) -> int:
    from std_msgs.msg import String
    from rabbit_msgs.msg import Push
    from rabbit_runtime import topics
    with _session(args) as s:
        topic = s.name(topics.WALK_COMMAND)
        messages = [(String, topic, String(data=args.verb))]
        if getattr(args, "push", None):
            # with the start, in one go: a lockstep graph walks on between two commands, and a robot
            # enabled to walk without its push tips back within a few seconds of sim time
            messages.append((Push, s.name(topics.SIM_PUSH), _push_message(s, *args.push)))
        _publish_once(s, *messages)
    push = f" with a push of {args.push[0]:g} N for {args.push[1]:g} s" if getattr(args, "push", None) else ""
    print(f"{args.verb} sent on {topic}{push}")
    return 0


def cmd_push(args) -> int:
    from rabbit_msgs.msg import Push
    from rabbit_runtime import topics
    with _session(args) as s:
        topic = s.name(topics.SIM_PUSH)
        _publish_once(s, (Push, topic, _push_message(s, args.force, args.duration, args.vertical)))
    print(f"push {args.force:g} N forward, {args.vertical:g} N up, for {args.duration:g} s sent on {topic}")
    return 0


def cmd_gait(args) -> int:
    from rabbit_msgs.srv import SwitchGait
    from rabbit_runtime import topics
    with _session(args) as s:
        res = _call(s, SwitchGait, s.name(topics.SWITCH_GAIT), SwitchGait.Request(gait=args.name))
    if not res.accepted:
        print(f"rabbit: gait {args.name} refused: {res.message}", file=sys.stderr)
        return 1
    print(f"gait {args.name} accepted{': ' + res.message if res.message else ''} (applied at the next impact)")
    return 0


# --------------------------------------------------------------------------------------- parser

def _session(args) -> Session:
    return Session(args.timeout, getattr(args, "namespace", "/"))


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT_S, metavar="S",
                   help=f"seconds to wait for the node, topic or service (default {DEFAULT_TIMEOUT_S:g})")
    p.add_argument("--namespace", default="/", metavar="NS",
                   help="the graph's ROS namespace (rabbit walk --namespace NS): relative names are taken in it, "
                        "cmd addresses its topics and service (default /)")


def register(subparsers: Any) -> None:
    fmt = argparse.RawDescriptionHelpFormatter
    topic = subparsers.add_parser("topic", help="list, echo, hz a topic of the running graph", description=__doc__,
                                  formatter_class=fmt).add_subparsers(dest="verb", metavar="VERB", required=True)
    p = topic.add_parser("list", help="topics and their types")
    p.add_argument("-t", "--show-types", action="store_true", default=True, help="(default) show types")
    p.add_argument("--names-only", dest="show_types", action="store_false", help="names only")
    p.add_argument("--spin-time", type=float, default=SPIN_TIME_S, help=SPIN_TIME_HELP)
    _common(p)
    p.set_defaults(func=topic_list)
    p = topic.add_parser("echo", help="print a topic's messages, decoded")
    p.add_argument("topic")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--once", action="store_true", help="one message, then exit")
    g.add_argument("-n", "--count", type=int, default=None, metavar="N", help="N messages, then exit")
    p.add_argument("--field", metavar="a.b", help="print only this field (dotted path)")
    p.add_argument("--wait", type=float, default=None, metavar="S",
                   help="with --once/-n: fail if the messages have not come within S seconds")
    _common(p)
    p.set_defaults(func=topic_echo)
    p = topic.add_parser("hz", help="a topic's receive rate")
    p.add_argument("topic")
    p.add_argument("--window", type=int, default=1000, metavar="N", help="messages the rate is taken over")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="stop after S seconds")
    _common(p)
    p.set_defaults(func=topic_hz)

    node = subparsers.add_parser("node", help="list the graph's nodes").add_subparsers(dest="verb", metavar="VERB",
                                                                                       required=True)
    p = node.add_parser("list", help="fully qualified node names")
    p.add_argument("--spin-time", type=float, default=SPIN_TIME_S, help=SPIN_TIME_HELP)
    _common(p)
    p.set_defaults(func=node_list)

    param = subparsers.add_parser("param", help="a node's parameters (list, get, set)").add_subparsers(
        dest="verb", metavar="VERB", required=True)
    p = param.add_parser("list", help="parameter names of NODE")
    p.add_argument("node")
    _common(p)
    p.set_defaults(func=param_list)
    p = param.add_parser("get", help="type, value and description of a parameter")
    p.add_argument("node")
    p.add_argument("name")
    _common(p)
    p.set_defaults(func=param_get)
    p = param.add_parser("set", help="set a parameter (VALUE in YAML)")
    p.add_argument("node")
    p.add_argument("name")
    p.add_argument("value")
    _common(p)
    p.set_defaults(func=param_set)

    cmd = subparsers.add_parser("cmd", help="command the graph: start, stop, push, gait").add_subparsers(
        dest="verb", metavar="VERB", required=True)
    for verb in ("start", "stop"):
        p = cmd.add_parser(verb, help=f"'{verb}' on /rabbit/cmd/walk")
        if verb == "start":
            p.add_argument("--push", nargs=2, type=float, metavar=("FORCE", "DURATION"),
                           help="with the start, push the hip forward FORCE [N] for DURATION [s] (the push start "
                                "rabbit walk does; sent together, so the robot does not tip back first)")
        _common(p)
        p.set_defaults(func=cmd_walk)
    p = cmd.add_parser("push", help="push the hip (rabbit_msgs/Push on /rabbit/sim/push)")
    p.add_argument("force", type=float, help="forward force [N]")
    p.add_argument("duration", type=float, help="duration [s]")
    p.add_argument("--vertical", type=float, default=0.0, metavar="N", help="upward force [N] (default 0)")
    _common(p)
    p.set_defaults(func=cmd_push)
    p = cmd.add_parser("gait", help="switch gait at the next impact (/rabbit/hzd/switch_gait)")
    p.add_argument("name", help="a shipped gait (e.g. walk_1p00) or a gait file")
    _common(p)
    p.set_defaults(func=cmd_gait)


__all__ = ["register", "Session", "subscription_qos", "to_plain", "select_field", "make_parameter_value",
           "GraphToolError"]
