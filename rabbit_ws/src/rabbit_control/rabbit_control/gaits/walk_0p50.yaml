# RABBIT gait (rabbit_control.hzd.gait). Coefficients in rad.
schema: rabbit_gait/1
name: walk_0p50
model_fingerprint: e223270b4d4fd329
bezier_degree: 6
theta_plus_rad: -0.19290301616143726
theta_minus_rad: 0.2411046233307101
alpha_rad:
  stance_hip:
  - -0.39532145045811173
  - -0.28129506476935817
  - -0.17625613941928622
  - 0.04060604510722035
  - 0.07640531913893779
  - 0.09861520305764634
  - 0.1045125760030631
  stance_knee:
  - 0.3858994341678964
  - 0.26751874780890905
  - 0.13646285562919436
  - 0.006156953723182339
  - 0.01620916979071024
  - 0.10842241129985224
  - 0.2542466602298414
  swing_hip:
  - 0.1045125760030631
  - 0.07482413725033452
  - -0.015327806437289324
  - -0.3167074240069158
  - -0.45976837644432694
  - -0.4472433579611487
  - -0.39532145045811173
  swing_knee:
  - 0.2542466602298414
  - 0.42648609736237986
  - 0.6520215149853886
  - 1.1785068866942963
  - 0.8349633265761036
  - 0.6154730820329304
  - 0.3858994341678964
figures:
  speed_mps: 0.5000000011008391
  step_length_m: 0.3399999998594863
  step_period_s: 0.6799999982218314
  delta_zero_sq: 0.6834050164256941
  exists: true
  stable: true
  cost_J: 250.57073942211588
  peak_torque_nm: 14.546518229231484
  min_normal_force_n: 212.28070965698606
  max_friction_ratio: 0.27756952352037306
  sigma_minus: 19.16106810475799
  v_zero_minus: -58.118374962226454
  v_zero_max: 84.5025925479421
  min_theta_dot_rps: 0.49881913806782374
  min_mid_step_clearance_m: 0.06829776318770114
  min_knee_rad: 0.06916785287337811
  max_knee_rad: 0.8331298813601393
  impact_normal_impulse_ns: 16.441370568985974
  impact_friction_ratio: 0.47744314590352777
  touchdown_velocity_z_mps: -0.4086273813103598
  liftoff_velocity_z_mps: 0.49156901745754883
design:
  speed_mps: 0.5
  step_length_m: 0.34
  step_length_range_m:
  - 0.25
  - 0.5
  name: walk_0p50
  mu: 0.6
  friction_margin: 0.1
  max_torque_nm: 100.0
  min_normal_force_n: 60.0
  clearance_m: 0.04
  knee_margin_rad: 0.05
  delta_sq_range:
  - 0.05
  - 0.85
  sigma_reserve: 0.3
  min_foot_speed_mps: 0.05
  min_reach_m: 0.005
  bezier_degree: 6
  n_grid: 40
  max_iterations: 200
