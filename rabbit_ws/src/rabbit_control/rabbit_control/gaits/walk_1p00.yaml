# RABBIT gait (rabbit_control.hzd.gait). Coefficients in rad.
schema: rabbit_gait/1
name: walk_1p00
model_fingerprint: e223270b4d4fd329
bezier_degree: 6
theta_plus_rad: -0.24182459451269223
theta_minus_rad: 0.3268420504220674
alpha_rad:
  stance_hip:
  - -0.8486967641651426
  - -0.7486037744595093
  - -0.6270323545711152
  - -0.4075076491652812
  - -0.2995560652885348
  - -0.21517932918146362
  - -0.15302374106938196
  stance_knee:
  - 0.5131105711639002
  - 0.5001420877835748
  - 0.4082305552735338
  - 0.15389810737943438
  - 0.08183169251433722
  - 0.12792939655590704
  - 0.2590978148418983
  swing_hip:
  - -0.15302374106938196
  - -0.1328541305389211
  - -0.24256489774701298
  - -0.660255315858957
  - -0.8687935875348138
  - -0.8994157367846669
  - -0.8486967641651426
  swing_knee:
  - 0.2590978148418983
  - 0.41556630356242086
  - 0.6358331773636782
  - 0.9951372018361668
  - 0.8539826151074789
  - 0.7062002372880181
  - 0.5131105711639002
figures:
  speed_mps: 0.9999999997922253
  step_length_m: 0.4400000001386866
  step_period_s: 0.4400000002301075
  delta_zero_sq: 0.572977896604576
  exists: true
  stable: true
  cost_J: 1930.169462597061
  peak_torque_nm: 52.88573349547146
  min_normal_force_n: 88.93893065772778
  max_friction_ratio: 0.42728312184671297
  sigma_minus: 32.184560730351414
  v_zero_minus: -221.16455805442138
  v_zero_max: 88.24209423326519
  min_theta_dot_rps: 1.1103700717256613
  min_mid_step_clearance_m: 0.05870845227052546
  min_knee_rad: 0.15175092754973726
  max_knee_rad: 0.8007676542813394
  impact_normal_impulse_ns: 26.263473810093974
  impact_friction_ratio: 0.5000000008757554
  touchdown_velocity_z_mps: -0.6921802362815812
  liftoff_velocity_z_mps: 0.7676102282761246
design:
  speed_mps: 1.0
  step_length_m: 0.44
  step_length_range_m:
  - 0.25
  - 0.5
  name: walk_1p00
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
