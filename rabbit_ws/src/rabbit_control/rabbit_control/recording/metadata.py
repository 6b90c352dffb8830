"""The MCAP metadata records a RABBIT recording carries besides rosbag2's own."""

# How the run was made: mode, container, gait, law, scenario (`rabbit walk --record`).
GRAPH_METADATA = "rabbit_graph"
# The run's node-keyed ROS 2 params file, as every node was started from it (key "params_yaml"):
# `rabbit replay --verify` starts its fresh nodes from it.
PARAMS_METADATA = "rabbit_params"
# A recording made in a namespace other than "/" (``{"namespace": "/robot1"}``): its topics are
# stored under their names in the default namespace (/rabbit/hw/sensors, /clock), so every tool reads
# it as any other; this record says where they were on the wire (/robot1/rabbit/hw/sensors, ...).
NAMESPACE_METADATA = "rabbit_namespace"
