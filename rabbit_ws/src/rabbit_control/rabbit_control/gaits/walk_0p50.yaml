# RABBIT gait (rabbit_control.hzd.gait). Coefficients in rad.
schema: rabbit_gait/1
name: walk_0p50
model_fingerprint: e223270b4d4fd329
bezier_degree: 6
theta_plus_rad: -0.19288974622569022
theta_minus_rad: 0.24111825571668752
alpha_rad:
  stance_hip:
  - -0.39523649710278574
  - -0.28121870292558826
  - -0.17616966259311173
  - 0.04070604979211343
  - 0.07652882170431335
  - 0.09873773514995741
  - 0.10463321137472156
  stance_knee:
  - 0.3859417522771814
  - 0.26755535992638035
  - 0.1364688534235857
  - 0.0061509214292181464
  - 0.01620285959557153
  - 0.10840622412396371
  - 0.2542183392069223
  swing_hip:
  - 0.10463321137472156
  - 0.07494031012335525
  - -0.01521437141748653
  - -0.31656244845203474
  - -0.45963352390057133
  - -0.4471365895288184
  - -0.39523649710278574
  swing_knee:
  - 0.2542183392069223
  - 0.4264421599590317
  - 0.6519688528207582
  - 1.1785487533722772
  - 0.8350499644516474
  - 0.6155441982063123
  - 0.3859417522771814
figures:
  speed_mps: 0.5000000024455081
  step_length_m: 0.33999999981076917
  step_period_s: 0.6799999962956473
  delta_zero_sq: 0.6834214845189338
  exists: true
  stable: true
  cost_J: 250.57071048911496
  peak_torque_nm: 14.550242908683224
  min_normal_force_n: 212.29428133082422
  max_friction_ratio: 0.2775674986527654
  sigma_minus: 19.16096713530552
  v_zero_minus: -58.11473938325702
  v_zero_max: 84.50408666365729
  min_theta_dot_rps: 0.49882892845746757
  min_mid_step_clearance_m: 0.06830803019492154
  min_knee_rad: 0.06916152594308142
  max_knee_rad: 0.8331645731526677
  impact_normal_impulse_ns: 16.440815490039537
  impact_friction_ratio: 0.4775029494528666
  touchdown_velocity_z_mps: -0.408615258122452
  liftoff_velocity_z_mps: 0.4915513929484919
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
