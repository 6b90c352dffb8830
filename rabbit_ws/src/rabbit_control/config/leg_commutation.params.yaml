# Every parameter of node 'leg_commutation', at its default (generated from its setting() declarations;
# `ros2 run <package> leg_commutation --help` prints the same). Use with --params-file FILE.
leg_commutation:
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
    # accept an input cycle only within this many cycles after the last one acted on (the first: 0 or within this of the clock's cycle); others are rejected, counted and reported (int [cycles]; in [1, 1000000])
    cycle_window: 64
    # the active gait: a name of the shipped library or a gait file (str)
    gait: walk_0p75
    # sim time at which walking starts without a message (reproducible lockstep starts); unset = on /rabbit/cmd/walk "start" (float [s]; in [0.0, 1000000.0])
    # start_walking_at_s:   (unset)
    # forward touchdown accepted at s >= this (float; in [0.0, 1.0])
    guard_s_forward: 0.8
    # backward touchdown accepted at s <= this (float; in [0.0, 1.0])
    guard_s_backward: 0.2
    # theta_dot below -this is walking backward (float [rad/s]; in [0.0, 5.0])
    direction_rate_rad_s: 0.05
    # no touchdown accepted earlier in a step (float [s]; in [0.0, 5.0])
    min_time_in_phase_s: 0.15
    # stance switch open this long in single support is a fall (float [s]; in [0.0, 5.0])
    liftoff_timeout_s: 0.05
    # hip below this is a fall (float [m]; in [0.0, 1.0])
    hip_min_height_m: 0.5
    # |torso pitch| above this is a fall (float [rad]; in [0.05, 3.141592653589793])
    torso_max_pitch_rad: 0.7
    # a knee below this is a fall (kneeling, collapsing) (float [m]; in [0.0, 0.8])
    knee_min_height_m: 0.2
    # walk start: margin for choosing the front leg (float [rad]; in [0.0, 0.5])
    front_leg_hysteresis_rad: 0.02
