# RABBIT gait (rabbit_control.hzd.gait). Coefficients in rad.
schema: rabbit_gait/1
name: walk_0p60
model_fingerprint: e223270b4d4fd329
bezier_degree: 6
theta_plus_rad: -0.20157620331079573
theta_minus_rad: 0.2587948750864452
alpha_rad:
  stance_hip:
  - -0.44705957448336836
  - -0.3381813561745892
  - -0.2274001297253843
  - -0.016224670972787264
  - 0.03521839441912412
  - 0.07448788031639404
  - 0.09425349894937372
  stance_knee:
  - 0.40918526513586895
  - 0.3174989735992316
  - 0.20008758015862382
  - 0.03881538054267485
  - 0.03304062181180592
  - 0.10986216150695181
  - 0.24730127506486668
  swing_hip:
  - 0.09425349894937372
  - 0.0782184180663136
  - -0.004402052225885902
  - -0.3153257218661362
  - -0.4904054092560012
  - -0.49283141282231097
  - -0.44705957448336836
  swing_knee:
  - 0.24730127506486668
  - 0.4094501691184186
  - 0.6228703281271324
  - 1.074533894221988
  - 0.8227479797612702
  - 0.6269213537401283
  - 0.40918526513586895
figures:
  speed_mps: 0.5999999997426226
  step_length_m: 0.36000000001070787
  step_period_s: 0.6000000002752238
  delta_zero_sq: 0.6680493015883547
  exists: true
  stable: true
  cost_J: 414.56997809023557
  peak_torque_nm: 17.559661519394993
  min_normal_force_n: 196.15156061005914
  max_friction_ratio: 0.2986773137225385
  sigma_minus: 21.504213942640064
  v_zero_minus: -76.75218277352003
  v_zero_max: 88.86526788891675
  min_theta_dot_rps: 0.6238074039661393
  min_mid_step_clearance_m: 0.06226570560938399
  min_knee_rad: 0.09163798879015154
  max_knee_rad: 0.7946379139978765
  impact_normal_impulse_ns: 17.887569602881456
  impact_friction_ratio: 0.5000000000645537
  touchdown_velocity_z_mps: -0.4380169572847118
  liftoff_velocity_z_mps: 0.5326094672970019
design:
  speed_mps: 0.6
  step_length_m: 0.36
  step_length_range_m:
  - 0.25
  - 0.5
  name: walk_0p60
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
