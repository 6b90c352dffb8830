"""Every topic and service of the graph, in one place (docs/CONVENTIONS.md, "Topics").

No module of the project spells a topic name by hand: the bridge, the nodes, the
recorder, `rabbit walk`, replay and the tests all take them from here.
"""

CLOCK = "/clock"
DIAGNOSTICS = "/diagnostics"

# the hardware boundary: what the dSPACE board read and wrote
HW_SENSORS = "/rabbit/hw/sensors"          # rabbit_msgs/RawSensors, sample k
HW_COMMAND = "/rabbit/hw/command"          # rabbit_msgs/MotorCommand answering sample k

# the simulator (ground truth, status, pushes, start signal)
SIM_JOINT_STATES = "/rabbit/sim/joint_states"  # sensor_msgs/JointState, true q, v, applied effort
SIM_PLANT = "/rabbit/sim/plant"            # rabbit_msgs/PlantState
SIM_STATUS = "/rabbit/sim/status"          # rabbit_msgs/BridgeStatus (latched)
SIM_PUSH = "/rabbit/sim/push"              # rabbit_msgs/Push
SIM_START = "/rabbit/sim/start"            # std_msgs/Empty (latched): the bridge publishes sample 0

# between the control nodes
JOINT_STATES = "/rabbit/joint_states"      # sensor_msgs/JointState, measured
CONTACTS = "/rabbit/contacts"              # rabbit_msgs/ContactState
STATE = "/rabbit/state"                    # rabbit_msgs/HybridState
PHASE = "/rabbit/phase"                    # rabbit_msgs/GaitPhase
HZD_STATUS = "/rabbit/hzd/status"          # rabbit_msgs/HzdStatus

# commands to the graph
WALK_COMMAND = "/rabbit/cmd/walk"          # std_msgs/String: "start", "stop"
GAIT_COMMAND = "/rabbit/cmd/gait"          # std_msgs/String: the gait to switch to (latched)
SWITCH_GAIT = "/rabbit/hzd/switch_gait"    # service rabbit_msgs/srv/SwitchGait

# the recorder
RECORDER_READY = "/rabbit/recorder/ready"      # std_msgs/String (latched): subscribed to everything
RECORDER_PROGRESS = "/rabbit/recorder/progress"  # std_msgs/UInt64: sensor samples written (lockstep flow control)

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
