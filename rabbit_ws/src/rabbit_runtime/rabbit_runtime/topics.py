"""Every topic and service of the graph, in one place (docs/CONVENTIONS.md, "Topics").

No module of the project spells a topic name by hand: the bridge, the nodes, the
recorder, `rabbit walk`, replay and the tests all take them from here.

The graph's own names are relative: a node resolves them against its namespace, so
``--ros-args -r __ns:=/robot1`` moves a whole graph (its topics, its service, its clock)
to /robot1/rabbit/..., /robot1/clock, and two graphs share a ROS domain. In the default
namespace "/" they resolve to /rabbit/... and /clock, the names of every recording
(``resolve(name)``). The clock is the graph's own, like its simulator: rclpy's time
source subscribes to the absolute /clock, so every RABBIT node remaps that to the
graph's ``clock`` (``CLOCK_REMAP``). /diagnostics stays absolute (the ROS convention:
one aggregator for the domain; every status is named by its node's fully qualified name).
"""

CLOCK = "clock"                 # /clock in the default namespace
DIAGNOSTICS = "/diagnostics"

# the hardware boundary: what the dSPACE board read and wrote
HW_SENSORS = "rabbit/hw/sensors"          # rabbit_msgs/RawSensors, sample k
HW_COMMAND = "rabbit/hw/command"          # rabbit_msgs/MotorCommand answering sample k

# the simulator (ground truth, status, pushes, start signal)
SIM_JOINT_STATES = "rabbit/sim/joint_states"  # sensor_msgs/JointState, true q, v, applied effort
SIM_PLANT = "rabbit/sim/plant"            # rabbit_msgs/PlantState
SIM_STATUS = "rabbit/sim/status"          # rabbit_msgs/BridgeStatus (latched)
SIM_PUSH = "rabbit/sim/push"              # rabbit_msgs/Push
SIM_START = "rabbit/sim/start"            # std_msgs/Empty (latched): the bridge publishes sample 0

# between the control nodes
JOINT_STATES = "rabbit/joint_states"      # sensor_msgs/JointState, measured
CONTACTS = "rabbit/contacts"              # rabbit_msgs/ContactState
STATE = "rabbit/state"                    # rabbit_msgs/HybridState
PHASE = "rabbit/phase"                    # rabbit_msgs/GaitPhase
HZD_STATUS = "rabbit/hzd/status"          # rabbit_msgs/HzdStatus

# commands to the graph
WALK_COMMAND = "rabbit/cmd/walk"          # std_msgs/String: "start", "stop"
GAIT_COMMAND = "rabbit/cmd/gait"          # std_msgs/String: the gait to switch to (latched)
SWITCH_GAIT = "rabbit/hzd/switch_gait"    # service rabbit_msgs/srv/SwitchGait

# the recorder
RECORDER_READY = "rabbit/recorder/ready"      # std_msgs/String (latched): subscribed to everything
RECORDER_PROGRESS = "rabbit/recorder/progress"  # std_msgs/UInt64: samples written on every per-cycle topic (flow control)

# the lockstep end of a walk (rabbit walk's monitor; rabbit_sim_bridge.config.FLOW_CONTROLLED)
MONITOR_PROGRESS = "rabbit/monitor/progress"  # std_msgs/UInt64: samples the monitor consumed (truth, phase, status, command)
SIM_STOP = "rabbit/sim/stop"   # std_msgs/Empty: the walk is over; a lockstep bridge publishes no further sample, stays up

# A flow-controlled observer (the recorder, the walk monitor) publishes its progress on its progress
# topic above at least every this many samples it handles (not a name: GRAPH_NAMES and `absolute` skip it).
PROGRESS_EVERY = 50

# Every topic and service name of the graph (CLOCK included; DIAGNOSTICS is the domain's).
GRAPH_NAMES = (CLOCK, HW_SENSORS, HW_COMMAND, SIM_JOINT_STATES, SIM_PLANT, SIM_STATUS, SIM_PUSH, SIM_START,
               JOINT_STATES, CONTACTS, STATE, PHASE, HZD_STATUS, WALK_COMMAND, GAIT_COMMAND, SWITCH_GAIT,
               RECORDER_READY, RECORDER_PROGRESS, MONITOR_PROGRESS, SIM_STOP)

# Every topic `rabbit walk --record` records, with its type.
RECORDED = {
    CLOCK: "rosgraph_msgs/msg/Clock",
    HW_SENSORS: "rabbit_msgs/msg/RawSensors",
    HW_COMMAND: "rabbit_msgs/msg/MotorCommand",
    SIM_JOINT_STATES: "sensor_msgs/msg/JointState",
    SIM_PLANT: "rabbit_msgs/msg/PlantState",
    SIM_STATUS: "rabbit_msgs/msg/BridgeStatus",
    SIM_PUSH: "rabbit_msgs/msg/Push",
    JOINT_STATES: "sensor_msgs/msg/JointState",
    CONTACTS: "rabbit_msgs/msg/ContactState",
    STATE: "rabbit_msgs/msg/HybridState",
    PHASE: "rabbit_msgs/msg/GaitPhase",
    HZD_STATUS: "rabbit_msgs/msg/HzdStatus",
    DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
    WALK_COMMAND: "std_msgs/msg/String",
    GAIT_COMMAND: "std_msgs/msg/String",
}

# One message per sample on each of these (the recorder's completeness check).
PER_CYCLE = (HW_SENSORS, SIM_JOINT_STATES, SIM_PLANT, JOINT_STATES, CONTACTS, STATE, PHASE, HZD_STATUS, HW_COMMAND)

# The control path, in the order a sample travels it.
CONTROL_PATH = (HW_SENSORS, JOINT_STATES, CONTACTS, STATE, PHASE, HW_COMMAND)


DEFAULT_NAMESPACE = "/"

# rclpy's time source (and any other /clock reader) follows the graph's clock, not the domain's:
# a node-local remap rule, the replacement resolved in the node's namespace ("/clock" itself in "/").
CLOCK_REMAP = ("-r", "/clock:=" + CLOCK)


def namespace_of(ns: str) -> str:
    """``ns`` as a node's namespace: absolute, no trailing '/' ('' and '/' are the default '/').

    Raises:
        ValueError: not a valid ROS namespace (tokens of letters, digits, '_', not starting with a digit).
    """
    text = (ns or "").strip()
    if not text.startswith("/"):
        text = "/" + text
    text = text.rstrip("/") or "/"
    if text != "/":
        for token in text[1:].split("/"):
            if not token or not (token[0].isalpha() or token[0] == "_") \
                    or not all(c.isalnum() and c.isascii() or c == "_" for c in token):
                raise ValueError(f"namespace {ns!r}: expected /name[/name...] of letters, digits and '_', "
                                 "each not starting with a digit")
    return text


def resolve(name: str, namespace: str = DEFAULT_NAMESPACE) -> str:
    """The absolute name of ``name`` for a node in ``namespace`` (rcl's rule for names without
    '~' or substitutions): an absolute name as it is, a relative one under the namespace. With
    the default namespace, the name a recording gives the topic."""
    if name.startswith("/"):
        return name
    ns = namespace_of(namespace)
    return ("" if ns == "/" else ns) + "/" + name


def unresolve(name: str, namespace: str = DEFAULT_NAMESPACE) -> str:
    """A topic's absolute name as seen in ``namespace`` -> its name in the default namespace (the
    namespace prefix taken off: /robot1/rabbit/hw/sensors -> /rabbit/hw/sensors); a name outside
    the namespace (/diagnostics, another graph's) as it is."""
    ns = namespace_of(namespace)
    if ns != "/" and name.startswith(ns + "/"):
        return name[len(ns):]
    return name


def in_namespace(name: str, namespace: str = DEFAULT_NAMESPACE) -> bool:
    """``name`` (absolute) lies in ``namespace`` (every name lies in the default one)."""
    ns = namespace_of(namespace)
    return ns == "/" or name.startswith(ns + "/")


_LOCAL = {resolve(n): n for n in GRAPH_NAMES}


def local(name: str) -> str:
    """A graph topic given by its name in the default namespace (as recordings, reports and users
    spell it: /rabbit/hw/sensors, /clock) -> the graph's relative name (rabbit/hw/sensors, clock),
    which a node resolves in its own namespace; any other name as it is."""
    return _LOCAL.get(name, name)


class _InDefaultNamespace:
    """Every name of this module resolved in the default namespace ("/rabbit/hw/sensors", "/clock"):
    the names recordings store their topics under (the recorder stores a namespaced graph's topics
    under these too). What reads or writes recordings -- reader, report, verify, replay -- uses these
    (``from rabbit_runtime.topics import absolute as T``); RECORDED, PER_CYCLE and CONTROL_PATH
    likewise, by absolute name."""

    def __init__(self, names: dict) -> None:
        for key, value in names.items():
            if isinstance(value, str) and key.isupper():
                setattr(self, key, resolve(value))
        self.RECORDED = {resolve(t): ty for t, ty in RECORDED.items()}
        self.PER_CYCLE = tuple(resolve(t) for t in PER_CYCLE)
        self.CONTROL_PATH = tuple(resolve(t) for t in CONTROL_PATH)
        self.GRAPH_NAMES = tuple(resolve(t) for t in GRAPH_NAMES)


absolute = _InDefaultNamespace({k: v for k, v in dict(globals()).items() if k.isupper() and k != "DEFAULT_NAMESPACE"})
