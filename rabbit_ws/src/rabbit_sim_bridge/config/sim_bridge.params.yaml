# Every parameter of node 'sim_bridge', at its default (generated from its setting() declarations;
# `ros2 run <package> sim_bridge --help` prints the same). Use with --params-file FILE.
sim_bridge:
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
    # seed of the switch-bounce random numbers (int; in [0, 2147483647])
    seed: 0
    # initial coordinates (base_x, base_z, base_pitch, left_hip, left_knee, right_hip, right_knee); unset = the simulator's standing default (float[] [m, m, rad x5]; in [-1000000.0, 1000000.0])
    # initial_q:   (unset)
    # initial rates of the seven coordinates; unset = at rest (float[] [m/s, rad/s]; in [-1000.0, 1000.0])
    # initial_v:   (unset)
    # feet on the ground at start (str; one of both, left, right, none)
    initial_contact: both
    # sim time of a scheduled hip push; unset = none (deterministic in lockstep) (float [s]; in [0.0, 1000000.0])
    # push_at_s:   (unset)
    # scheduled push, forward component (float [N]; in [-2000.0, 2000.0])
    push_force_x_n: 0.0
    # scheduled push, vertical component (float [N]; in [-2000.0, 2000.0])
    push_force_z_n: 0.0
    # scheduled push duration (float [s]; in [0.0, 10.0])
    push_duration_s: 0.0
    # lockstep: re-publish the waiting sample after this much wall time (float [s]; in [0.005, 10.0])
    republish_period_s: 0.1
    # cycles between /rabbit/sim/status messages (int [cycles]; in [1, 10000000])
    status_period_cycles: 667
    # stop stepping after this many cycles; 0 = never (int [cycles]; in [0, 4611686018427387904])
    max_cycles: 0
    # do not publish sample 0 before a message on /rabbit/sim/start (std_msgs/Empty), so a monitor or recorder can subscribe to everything first (bool)
    wait_for_start: false
    # wall time to wait after the start signal (float [s]; in [0.0, 60.0])
    start_delay_s: 0.0
    # on exit, write the final counters (JSON) here: what was published; unset = nowhere (str)
    # final_status_file:   (unset)
    # realtime: a late command is held from the next tick on (hold: the newest value wins, as a DAC) or never applied (drop) (str; one of hold, drop)
    late_commands: hold
    # realtime: stop blocking in the executor this long before a tick and poll until it (float [s]; in [0.0, 0.0015])
    spin_margin_s: 0.0003
    # realtime: after publishing a sample, poll the executor (instead of blocking) until this long after it, until the command answering it is in; 0 = off (float [s]; in [0.0, 0.0015])
    command_poll_s: 0.0
    # realtime: the poll for the command (command_poll_s) begins this long after the sample (before: a blocking wait) (float [s]; in [0.0, 0.0015])
    command_poll_from_s: 0.0
    # lockstep flow control: hold sample k while the recorder (/rabbit/recorder/progress) is more than this many samples behind; 0 = off (int [cycles]; in [0, 100000])
    recorder_window_cycles: 0
    # lockstep flow control: hold sample k while the walk monitor of rabbit walk (/rabbit/monitor/progress) is more than this many samples behind; 0 = off (rabbit walk sets it in lockstep) (int [cycles]; in [0, 100000])
    monitor_window_cycles: 0
    # realtime watchdog: after this many consecutive ticks without a usable command (none on time, no late one to hold), the periods get the safe torque (watchdog_torque) until a command is applied again; 0 = off (int [cycles]; in [0, 1000000])
    watchdog_cycles: 5
    # realtime watchdog's safe torque: damping (u = -K qdot on the four joints, K = watchdog_damping_nms_rad, qdot the plant's joint rates, saturated at the torque limit) or zero (str; one of damping, zero)
    watchdog_torque: damping
    # realtime watchdog: K of the damping safe torque (the controller's safe command uses 20) (float [N m s/rad]; in [0.0, 1000.0])
    watchdog_damping_nms_rad: 20.0
    # lockstep: report a stall (status, /diagnostics, log, final counters) when one input -- the command answering the current sample, or the progress of an observer holding it (recorder, walk monitor) -- is awaited longer than this wall time; 0 = never (float [s]; in [0.0, 1000000.0])
    stall_timeout_s: 10.0
    # every link mass of the plant scaled by this (robustness studies) (float; in [0.1, 10.0])
    plant_mass_scale: 1.0
    # every link inertia of the plant scaled by this (float; in [0.1, 10.0])
    plant_inertia_scale: 1.0
    # a load on the torso at its CoM (seed: +10 kg) (float [kg]; in [0.0, 100.0])
    plant_torso_extra_mass_kg: 0.0
    # plant torso: mass x this (x plant_mass_scale) (float; in [0.1, 10.0])
    plant_mass_scale_torso: 1.0
    # plant left femur: mass x this (x plant_mass_scale) (float; in [0.1, 10.0])
    plant_mass_scale_left_femur: 1.0
    # plant right femur: mass x this (x plant_mass_scale) (float; in [0.1, 10.0])
    plant_mass_scale_right_femur: 1.0
    # plant left tibia: mass x this (x plant_mass_scale) (float; in [0.1, 10.0])
    plant_mass_scale_left_tibia: 1.0
    # plant right tibia: mass x this (x plant_mass_scale) (float; in [0.1, 10.0])
    plant_mass_scale_right_tibia: 1.0
    # plant torso: inertia x this (x plant_inertia_scale) (float; in [0.1, 10.0])
    plant_inertia_scale_torso: 1.0
    # plant left femur: inertia x this (x plant_inertia_scale) (float; in [0.1, 10.0])
    plant_inertia_scale_left_femur: 1.0
    # plant right femur: inertia x this (x plant_inertia_scale) (float; in [0.1, 10.0])
    plant_inertia_scale_right_femur: 1.0
    # plant left tibia: inertia x this (x plant_inertia_scale) (float; in [0.1, 10.0])
    plant_inertia_scale_left_tibia: 1.0
    # plant right tibia: inertia x this (x plant_inertia_scale) (float; in [0.1, 10.0])
    plant_inertia_scale_right_tibia: 1.0
    # plant torso: CoM offset x this (float; in [0.1, 3.0])
    plant_com_scale_torso: 1.0
    # plant left femur: CoM offset x this (float; in [0.1, 3.0])
    plant_com_scale_left_femur: 1.0
    # plant right femur: CoM offset x this (float; in [0.1, 3.0])
    plant_com_scale_right_femur: 1.0
    # plant left tibia: CoM offset x this (float; in [0.1, 3.0])
    plant_com_scale_left_tibia: 1.0
    # plant right tibia: CoM offset x this (float; in [0.1, 3.0])
    plant_com_scale_right_tibia: 1.0
    # a point mass added to the plant on plant_point_mass_link (float [kg]; in [0.0, 100.0])
    plant_point_mass_kg: 0.0
    # the link carrying the point mass (str; one of torso, left_femur, right_femur, left_tibia, right_tibia)
    plant_point_mass_link: torso
    # where: distance from the link's proximal joint along it (torso: above the hip; femur from the hip, tibia from the knee) (float [m]; in [0.0, 1.0])
    plant_point_mass_at_m: 0.0
    # the plant's gear friction (viscous and Coulomb, IJRR Table 1) scaled by this (joint_friction switches it off altogether) (float; in [0.0, 10.0])
    plant_friction_scale: 1.0
    # the floor this far above the boom's reference floor (the boom's pivot is this much lower relative to the walking surface: the measured hip height reads this much high) (float [m]; in [-0.3, 0.3])
    plant_ground_height_m: 0.0
    # ground model: rigid (seed eqs. 3, 5) or compliant (Hunt-Crossley) (str; one of rigid, compliant)
    ground: rigid
    # RK4 steps per control period on rigid ground (int; in [1, 1000])
    rigid_substeps: 1
    # RK4 steps per period on compliant ground (0.15 ms: stiff contact) (int; in [1, 10000])
    compliant_substeps: 10
    # viscous + Coulomb gear friction in the plant (IJRR Table 1) (bool)
    joint_friction: true
    # Coulomb sgn(qd) regularised as qd / sqrt(qd^2 + eps^2) (float [rad/s]; in [1e-09, 10.0])
    friction_smoothing_radps: 0.05
    # actuator saturation; unset = actuators.torque_limit_nm of the parameter file (float [N m]; in [1e-09, 10000.0])
    # torque_limit_nm:   (unset)
    # ground friction coefficient mu; unset = ground.friction_coefficient of the parameter file (float; in [1e-09, 10.0])
    # friction_coefficient:   (unset)
    # compliant ground stiffness k: 1 mm under half RABBIT's weight (float [N/m^n]; in [1e-09, 1000000000000.0])
    compliant_stiffness_n_per_m_n: 5000000.0
    # compliant ground exponent n (Hertz contact) (float; in [1e-09, 10.0])
    compliant_exponent: 1.5
    # Hunt-Crossley damping alpha (e ~ 1 - 2/3 alpha v) (float [s/m]; in [0.0, 1000.0])
    compliant_damping_s_per_m: 3.0
    # v_eps of the regularised Coulomb law on compliant ground (float [m/s]; in [1e-09, 10.0])
    compliant_slip_velocity_mps: 0.01
    # a foot on compliant ground faster than this is slipping (float [m/s]; in [1e-09, 10.0])
    compliant_slip_report_mps: 0.03
    # plant fall event: hip below this (float [m]; in [0.0, 2.0])
    fall_hip_height_m: 0.35
    # plant fall event: torso tip below this (float [m]; in [0.0, 3.0])
    fall_torso_tip_height_m: 0.5
    # plant fall event: a knee below this (float [m]; in [0.0, 1.0])
    fall_knee_height_m: 0.02
    # after a fall the state is held (robot lying still) (bool)
    freeze_on_fall: true
    # contact-point drift (m, and m/s) beyond which it is projected out (float [m]; in [1e-15, 0.01])
    drift_tolerance_m: 1.0e-10
    # precision of located events (touchdown, lift-off, slip) (float [s]; in [1e-15, 0.001])
    event_time_tolerance_s: 1.0e-10
    # more contact changes than this in one period = chatter (error) (int; in [1, 10000])
    max_transitions_per_period: 32
    # hip pushes STEP:S:FORCE_N:DURATION_S (step = impacts seen by the plant, s = the stance leg's phase in [0, 1], force + forward / - backward); as many as wanted (str[])
    # pushes: []   (empty)
    # (theta_plus, theta_minus) defining a push's phase s; unset = measured by the plant at each impact (the new stance leg's theta after it, the old one's before it) (float[] [rad]; in [-1.5, 1.5])
    # push_theta_range_rad:   (unset)
    # start off the given initial state: added to (base_pitch, stance hip, stance knee, swing hip, swing knee); single-support starts only (the stance foot stays pinned) (float[] [rad]; in [-0.5, 0.5])
    initial_offset_rad: [0.0, 0.0, 0.0, 0.0, 0.0]
    # added to the rates of the same five angles (float[] [rad/s]; in [-10.0, 10.0])
    initial_offset_rad_s: [0.0, 0.0, 0.0, 0.0, 0.0]
    # constant error added to the measured angles (torso, left_hip, left_knee, right_hip, right_knee) (float[] [rad]; in [-1.0, 1.0])
    fault_bias_rad: [0.0, 0.0, 0.0, 0.0, 0.0]
    # error growing at this rate from t = 0 on the same five angles (seed: a drifting torso encoder) (float[] [rad/s]; in [-1.0, 1.0])
    fault_drift_rad_s: [0.0, 0.0, 0.0, 0.0, 0.0]
    # standard deviation of Gaussian noise on the same five angles, every sample (seeded by fault_seed) (float[] [rad]; in [0.0, 1.0])
    fault_noise_rad: [0.0, 0.0, 0.0, 0.0, 0.0]
    # seed of the sensor-noise random numbers (int; in [0, 2147483647])
    fault_seed: 0
    # a contact switch stuck closed or open from fault_switch_from_s on (str; one of none, left_closed, left_open, right_closed, right_open)
    fault_switch: none
    # sim time the stuck switch fault begins (float [s]; in [0.0, 1000000.0])
    fault_switch_from_s: 0.0
    # samples lost: their counts are the previous sample's (the board read nothing new) (int[] [cycles]; in [0, 4611686018427387904])
    # fault_lost_sample_cycles: []   (empty)
    # also lose every N-th sample (cycles N, 2N, ...); 0 = off (int [cycles]; in [0, 1000000000])
    fault_lost_sample_every: 0
    # samples duplicated: sample k carries sample k-1's counts again and k+1 carries k's (one sample late), k+2 is on time (int[] [cycles]; in [0, 4611686018427387904])
    # fault_duplicate_sample_cycles: []   (empty)
    # a motor (incremental) encoder that misses edges (str; one of none, left_hip, left_knee, right_hip, right_knee)
    fault_lost_count_joint: none
    # sim time the edges are missed (float [s]; in [0.0, 1000000.0])
    fault_lost_count_at_s: 0.0
    # edges missed then (the count is off by this from then on; negative = extra edges) (int [counts]; in [-1000000, 1000000])
    fault_lost_counts: 0
    # contact-switch chatter after each contact change; 0 = off (float [s]; in [0.0, 1.0])
    bounce_s: 0.0
    # during the bounce, chance a sample reads the previous state (float; in [0.0, 1.0])
    chatter_probability: 0.5
    # compliant ground: a switch closes above this normal force (float [N]; in [0.0, 10000.0])
    switch_force_threshold_n: 0.0
