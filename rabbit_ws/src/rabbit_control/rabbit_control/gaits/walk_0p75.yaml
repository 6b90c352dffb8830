# RABBIT gait (rabbit_control.hzd.gait). Coefficients in rad.
schema: rabbit_gait/1
name: walk_0p75
model_fingerprint: e223270b4d4fd329
bezier_degree: 6
theta_plus_rad: -0.21674411857752254
theta_minus_rad: 0.28379959005315225
alpha_rad:
  stance_hip:
  - -0.5667493532820931
  - -0.4622685968166234
  - -0.34667685272731175
  - -0.1354051136500918
  - -0.06388927367069452
  - -0.005708336423901497
  - 0.030912936930628937
  stance_knee:
  - 0.44638038420212817
  - 0.38976789507418974
  - 0.28753035731239823
  - 0.08612479257402265
  - 0.05596815181580476
  - 0.11896460628151699
  - 0.2521432210380336
  swing_hip:
  - 0.030912936930628937
  - 0.030933252016687892
  - -0.055798692820538835
  - -0.4047977280969643
  - -0.5977561494058694
  - -0.6126607794542523
  - -0.5667493532820931
  swing_knee:
  - 0.2521432210380336
  - 0.40983029977163754
  - 0.61968417097042
  - 1.0039551355288958
  - 0.8174239741250307
  - 0.6480098827611671
  - 0.44638038420212817
figures:
  speed_mps: 0.7500000010808148
  step_length_m: 0.3899999998113371
  step_period_s: 0.5199999989990846
  delta_zero_sq: 0.6331444392043077
  exists: true
  stable: true
  cost_J: 815.2717934697902
  peak_torque_nm: 29.290329295122486
  min_normal_force_n: 160.55691481298908
  max_friction_ratio: 0.3326571283498244
  sigma_minus: 25.361089614349343
  v_zero_minus: -117.97797243420041
  v_zero_max: 91.84076820592854
  min_theta_dot_rps: 0.807050618656163
  min_mid_step_clearance_m: 0.057788166094608295
  min_knee_rad: 0.12095726127182814
  max_knee_rad: 0.7765031468154727
  impact_normal_impulse_ns: 20.78034673625099
  impact_friction_ratio: 0.4999999989528955
  touchdown_velocity_z_mps: -0.5194636723721506
  liftoff_velocity_z_mps: 0.6125773435649757
design:
  speed_mps: 0.75
  step_length_m: 0.39
  step_length_range_m:
  - 0.25
  - 0.5
  name: walk_0p75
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
