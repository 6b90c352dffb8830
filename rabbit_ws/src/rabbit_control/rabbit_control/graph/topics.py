"""The graph's topic names (docs/CONVENTIONS.md, "Topics") in one place."""

CLOCK = "/clock"
HW_SENSORS = "/rabbit/hw/sensors"
HW_COMMAND = "/rabbit/hw/command"
SIM_JOINT_STATES = "/rabbit/sim/joint_states"
SIM_PLANT = "/rabbit/sim/plant"
SIM_STATUS = "/rabbit/sim/status"
SIM_PUSH = "/rabbit/sim/push"
JOINT_STATES = "/rabbit/joint_states"
CONTACTS = "/rabbit/contacts"
STATE = "/rabbit/state"
PHASE = "/rabbit/phase"
HZD_STATUS = "/rabbit/hzd/status"
DIAGNOSTICS = "/diagnostics"
WALK_COMMAND = "/rabbit/cmd/walk"          # std_msgs/String: "start", "stop"
SWITCH_GAIT = "/rabbit/hzd/switch_gait"    # rabbit_msgs/srv/SwitchGait
GAIT_COMMAND = "/rabbit/cmd/gait"          # std_msgs/String: the gait to switch to (latched)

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
