# Every parameter of node 'hzd_controller', at its default (generated from its setting() declarations;
# `ros2 run <package> hzd_controller --help` prints the same). Use with --params-file FILE.
hzd_controller:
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
    # torso lean offset, + = forward (faster); settable while walking (float [rad]; in [-0.3, 0.3])
    torso_offset_rad: 0.0
    # compute the command as soon as the estimate is in, with the previous cycle's phase, and publish it when the cycle's own phase agrees (else computed again): the same commands, the controller's compute off the critical path; settable while running (bool)
    speculate: true
    # how the outputs are zeroed: joint PD (the robot's) or input-output linearisation (str; one of pd, iol)
    law: pd
    # PD proportional gain, hips (float [N m/rad]; in [0.0, 100000.0])
    pd_kp_hip_nm_rad: 2000.0
    # PD proportional gain, knees (float [N m/rad]; in [0.0, 100000.0])
    pd_kp_knee_nm_rad: 1500.0
    # PD derivative gain, hips (float [N m s/rad]; in [0.0, 1000.0])
    pd_kd_hip_nms_rad: 10.0
    # PD derivative gain, knees (float [N m s/rad]; in [0.0, 1000.0])
    pd_kd_knee_nms_rad: 10.0
    # pd law: add the nominal constraint torque u*(theta, theta_dot) (seed eq. 13) (bool)
    pd_feedforward: false
    # iol: y'' = -(kp/eps^2) y - (kd/eps) y' (default: 20 rad/s, critically damped) (float [1/s^2]; in [0.0, 1000000.0])
    iol_kp_1_s2: 400.0
    # iol derivative gain (float [1/s]; in [0.0, 10000.0])
    iol_kd_1_s: 40.0
    # iol: time-scale factor of the output dynamics (smaller = faster) (float; in [0.001, 10.0])
    iol_epsilon: 1.0
    # fraction of the parameter file's joint friction fed forward (float; in [0.0, 2.0])
    friction_scale: 1.0
    # joint speed scale of the regularised Coulomb term (float [rad/s]; in [0.0001, 10.0])
    friction_regularisation_rad_s: 0.2
    # saturation of every joint torque; unset = the parameter file's (float [N m]; in [0.1, 10000.0])
    # torque_limit_nm:   (unset)
    # safe command: u = -K_safe qdot (float [N m s/rad]; in [0.0, 1000.0])
    safe_damping_nms_rad: 20.0
    # an estimate older than this (vs the cycle answered) is stale (int [cycles]; in [0, 1000])
    max_state_age_cycles: 2
    # standing: add the double-support gravity torque (bool)
    stand_gravity_compensation: true
    # standing target (stance hip, stance knee, swing hip, swing knee); unset = the gait's hd(s = 0) (float[] [rad]; in [-3.141592653589793, 3.141592653589793])
    # standing_posture_rad:   (unset)
    # standing: margin for choosing the front leg (float [rad]; in [0.0, 0.5])
    front_leg_hysteresis_rad: 0.02
    # largest accepted torso lean offset (float [rad]; in [0.0, 1.0])
    torso_offset_max_rad: 0.3
    # rate at which a new lean offset is approached (float [rad/s]; in [0.001, 100.0])
    torso_offset_rate_rad_s: 0.5
    # after a gait switch, the output error at the impact is blended out over this much of s (0 = no blend: y jumps) (float; in [0.0, 1.0])
    switch_blend_s: 0.5
    # zero torque whenever the command would not be the safe one (MODE_PASSIVE) (bool)
    passive: false
