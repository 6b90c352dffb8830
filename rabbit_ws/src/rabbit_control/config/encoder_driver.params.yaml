# Every parameter of node 'encoder_driver', at its default (generated from its setting() declarations;
# `ros2 run <package> encoder_driver --help` prints the same). Use with --params-file FILE.
encoder_driver:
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
    # calibration offsets of the joint encoders (left_hip, left_knee, right_hip, right_knee), added to counts x 2 pi/cpr (float[] [rad]; in [-3.141592653589793, 3.141592653589793])
    joint_offsets_rad: [0.0, 0.0, 0.0, 0.0]
    # calibration offset of the torso encoder (float [rad]; in [-3.141592653589793, 3.141592653589793])
    torso_offset_rad: 0.0
    # calibration offset of the boom surge encoder (float [rad]; in [-3.141592653589793, 3.141592653589793])
    boom_surge_offset_rad: 0.0
    # calibration offset of the boom pitch encoder (float [rad]; in [-1.5707963267948966, 1.5707963267948966])
    boom_pitch_offset_rad: 0.0
    # distance reported at zero surge counts (float [m]; in [-1000000.0, 1000000.0])
    boom_x_offset_m: 0.0
    # joint angles from the absolute joint encoders or the aligned motor encoders (str; one of joint, motor)
    position_source: joint
    # motor vs joint encoder disagreement flagged as a mismatch (float [rad]; in [0.0001, 1.0])
    motor_mismatch_tolerance_rad: 0.01
    # samples in the least-squares velocity fit (delay (n-1)/2 cycles) (int [samples]; in [2, 64])
    velocity_window_samples: 7
    # samples needed after a start or gap before velocities are reported (int [samples]; in [2, 64])
    velocity_min_samples: 3
    # consecutive closed readings that accept a contact (int [samples]; in [1, 200])
    debounce_close_samples: 3
    # consecutive open readings that accept a lift-off (int [samples]; in [1, 200])
    debounce_open_samples: 3
    # detect and name motor/joint encoder disagreements as sensor faults (bool)
    check_encoder_faults: true
    # |motor - joint encoder| above this, persisting, is a sensor fault of that joint (quantisation bound: 1.27 mrad) (float [rad]; in [0.0001, 1.0])
    encoder_fault_tolerance_rad: 0.003
    # consecutive samples above the tolerance that declare the fault (int [samples]; in [1, 10000])
    encoder_fault_persistence_samples: 5
