# RABBIT gait (rabbit_control.hzd.gait). Coefficients in rad.
schema: rabbit_gait/1
name: walk_0p90
model_fingerprint: e223270b4d4fd329
bezier_degree: 6
theta_plus_rad: -0.23061030159514645
theta_minus_rad: 0.3109125493024955
alpha_rad:
  stance_hip:
  - -0.7189222639917343
  - -0.6173875598844704
  - -0.49701233346748985
  - -0.2798063136805106
  - -0.1859541345576093
  - -0.11177825469626898
  - -0.060500901779991456
  stance_knee:
  - 0.49351225853431735
  - 0.462943521358047
  - 0.3664439862840251
  - 0.13153686325271402
  - 0.07576697742123147
  - 0.1280509262139033
  - 0.25971523590611545
  swing_hip:
  - -0.060500901779991456
  - -0.04891097832807838
  - -0.14886846396464753
  - -0.537520657873209
  - -0.7408015183459389
  - -0.7664727680371627
  - -0.7189222639917343
  swing_knee:
  - 0.25971523590611545
  - 0.4164442346163654
  - 0.6332414813738699
  - 1.0029252447075898
  - 0.8490244035447385
  - 0.6925643750103725
  - 0.49351225853431735
figures:
  speed_mps: 0.9000000031995862
  step_length_m: 0.4199999992718175
  step_period_s: 0.46666666419853037
  delta_zero_sq: 0.5946628022399857
  exists: true
  stable: true
  cost_J: 1413.243166664282
  peak_torque_nm: 42.52331054253898
  min_normal_force_n: 118.5575558174096
  max_friction_ratio: 0.3796123816601008
  sigma_minus: 29.462219010807214
  v_zero_minus: -175.92087327662537
  v_zero_max: 90.51895445410598
  min_theta_dot_rps: 0.990358089286312
  min_mid_step_clearance_m: 0.059413726726296634
  min_knee_rad: 0.14450271802840345
  max_knee_rad: 0.7976692710246575
  impact_normal_impulse_ns: 24.147235623821704
  impact_friction_ratio: 0.49999999535501377
  touchdown_velocity_z_mps: -0.6287121947846213
  liftoff_velocity_z_mps: 0.7055464716273472
design:
  speed_mps: 0.9
  step_length_m: 0.42
  step_length_range_m:
  - 0.25
  - 0.5
  name: walk_0p90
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
