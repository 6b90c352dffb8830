# Every parameter of node 'estimator', at its default (generated from its setting() declarations;
# `ros2 run <package> estimator --help` prints the same). Use with --params-file FILE.
estimator:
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
    # first anchor x puts the hip at the boom's x (else initial_anchor_x_m) (bool)
    initial_anchor_from_boom: true
    # x of the first pinned foot when not taken from the boom (float [m]; in [-1000000.0, 1000000.0])
    initial_anchor_x_m: 0.0
    # at a leg switch, put the new anchor on the ground plane z = 0 (bool)
    anchor_on_ground: true
    # standing: the other foot must be this much further ahead to become the reference (float [rad]; in [0.0, 0.5])
    front_leg_hysteresis_rad: 0.02
    # invalidate when the boom and kinematic hip heights disagree (bool)
    check_boom_consistency: true
    # largest accepted |boom - kinematic| hip height (float [m]; in [0.001, 1.0])
    boom_height_tolerance_m: 0.1
    # largest accepted depth of the other foot below the ground (float [m]; in [0.001, 1.0])
    ground_penetration_tolerance_m: 0.05
    # detect torso-encoder and boom faults from the boom vs kinematic hip height in single support (bool)
    check_sensor_faults: true
    # fitted torso-encoder error above this, persisting, is a torso-encoder fault (float [rad]; in [0.0001, 1.0])
    torso_fault_tolerance_rad: 0.01
    # fitted boom hip-height offset above this, persisting, is a boom pitch encoder fault (float [m]; in [0.0001, 1.0])
    boom_fault_tolerance_m: 0.005
    # forgetting window of the boom/kinematic fit (int [samples]; in [10, 100000])
    fault_fit_window_samples: 200
    # rms spread of (hip x - stance foot x) in the window needed before the fit decides (float [m]; in [0.001, 1.0])
    fault_fit_min_spread_m: 0.03
    # consecutive fits beyond a tolerance that declare the fault (int [samples]; in [1, 100000])
    fault_persistence_samples: 10
