"""rabbit_runtime: what every RABBIT node shell shares.

rclpy-free (cores and tools may import them):
  settings   setting(), validation, NodeSpec: config classes <-> node parameters
  common     NodeCommonConfig (every node's parameters), node_spec()
  cycles     CycleClock: cycle <-> stamp, the period from the parameter file
  join       CycleJoin: the per-cycle join that makes lockstep deterministic
  bus        LocalBus: in-process delivery between composed nodes
  process    tune_process(): gc freeze, CPU affinity, SCHED_FIFO
  topics     every topic and service name of the graph

rclpy (node shells only):
  params     declare_spec(): a spec as ROS parameters; refusal of undeclared names
  qos        QoS per topic class
  diagnostics  Diagnostics: counters and /diagnostics
  node       RabbitNode: the shell base
  executor   spin_nodes(), share_time_source(), run_nodes()/run_node(): main()
"""
