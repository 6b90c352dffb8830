# RABBIT gait (rabbit_control.hzd.gait). Coefficients in rad.
schema: rabbit_gait/1
name: walk_0p60
model_fingerprint: e223270b4d4fd329
bezier_degree: 6
theta_plus_rad: -0.20157620312286606
theta_minus_rad: 0.2587948751131287
alpha_rad:
  stance_hip:
  - -0.4470595715143997
  - -0.3381813509627805
  - -0.22740012777673768
  - -0.016224661127263063
  - 0.035218391900102355
  - 0.0744878842361825
  - 0.09425350314766158
  stance_knee:
  - 0.4091852620747786
  - 0.31749896416707424
  - 0.20008758338050073
  - 0.03881535583142657
  - 0.03304062850669736
  - 0.10986215763545404
  - 0.2473012692226457
  swing_hip:
  - 0.09425350314766158
  - 0.07821842243591302
  - -0.004402030311784709
  - -0.31532575744264757
  - -0.4904054062897884
  - -0.4928314114827251
  - -0.4470595715143997
  swing_knee:
  - 0.2473012692226457
  - 0.40945016050588073
  - 0.6228702941626719
  - 1.0745339909208809
  - 0.8227479721036771
  - 0.6269213557514358
  - 0.4091852620747786
figures:
  speed_mps: 0.5999999997455918
  step_length_m: 0.3600000000105258
  step_period_s: 0.6000000002719512
  delta_zero_sq: 0.6680493046883417
  exists: true
  stable: true
  cost_J: 414.56997809927236
  peak_torque_nm: 17.559661583837595
  min_normal_force_n: 196.15156021981787
  max_friction_ratio: 0.29867730909237883
  sigma_minus: 21.504213935734285
  v_zero_minus: -76.75218200745887
  v_zero_max: 88.86526836159517
  min_theta_dot_rps: 0.6238074020520687
  min_mid_step_clearance_m: 0.062265709015076276
  min_knee_rad: 0.09163798381573449
  max_knee_rad: 0.7946379343768225
  impact_normal_impulse_ns: 17.887569626507986
  impact_friction_ratio: 0.5000000000637123
  touchdown_velocity_z_mps: -0.4380169563786391
  liftoff_velocity_z_mps: 0.5326094681940045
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
