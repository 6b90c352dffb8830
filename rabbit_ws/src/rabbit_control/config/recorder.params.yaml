# Every parameter of node 'recorder', at its default (generated from its setting() declarations;
# `ros2 run <package> recorder --help` prints the same). Use with --params-file FILE.
recorder:
  ros__parameters:
    # path of RABBIT's parameter file; unset = the installed config/rabbit_parameters.yaml (str)
    # robot_parameters:   (unset)
    # clock mode of the graph: lockstep (sim time; a node acts when its inputs of a cycle are in; reliable QoS with deep queues) or realtime (the bridge ticks on the wall clock; best effort, depth 1) (str; one of lockstep, realtime)
    mode: lockstep
    # lockstep: QoS of this node's control-path subscriptions (the control nodes' and the bridge's; the recorder and the tools keep their own; publishers stay reliable): best_effort (nothing can be lost on one host: the loop waits for this node; saves Fast DDS's per-message timer and acknowledgements), reliable (across hosts over UDP), or auto = best_effort with the project's one-host DDS profile in force, else reliable (rabbit_runtime.qos) (str; one of auto, best_effort, reliable)
    lockstep_readers: auto
    # executor when this process runs: rclpy's SingleThreadedExecutor or EventsExecutor (str; one of single, events)
    executor: single
    # CPUs to pin this node's process to, applied once after start-up (unset = no pinning; refused by the OS = a logged notice) (int[]; in [0, 1023])
    # cpu_affinity:   (unset)
    # SCHED_FIFO priority of this node's process (1..99; 0 = normal scheduling; refused by the OS = a logged notice) (int; in [0, 99])
    realtime_priority: 0
    # at exit, write here (JSON) how many messages this node published on each control-path topic it advertises (rabbit walk compares them with what its recorder wrote); unset = not written (str)
    # publication_counts_file:   (unset)
    # MCAP file to write (required; must end in .mcap) (str)
    # output:   (unset)
    # extra topics to record besides the graph's (name:=pkg/msg/Type or a name); unset = none (str[])
    # topics:   (unset)
    # also record topics that appear later (checked once a second) (bool)
    discover: true
    # chunk compression (str; one of zstd, lz4, none)
    compression: zstd
    # write the per-topic message counts here (JSON) at the end; unset = nowhere (str)
    # counts_file:   (unset)
    # JSON {record name: {key: text}} written as MCAP metadata records at the start (rabbit walk: the run's description) (str)
    # metadata_file:   (unset)
    # the run's node-keyed ROS 2 parameters file, embedded in the recording (rabbit replay --verify starts the nodes from it) (str)
    # params_file:   (unset)
