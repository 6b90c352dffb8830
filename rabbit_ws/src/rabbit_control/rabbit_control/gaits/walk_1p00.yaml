# RABBIT gait (rabbit_control.hzd.gait). Coefficients in rad.
schema: rabbit_gait/1
name: walk_1p00
model_fingerprint: e223270b4d4fd329
bezier_degree: 6
theta_plus_rad: -0.24177314878745634
theta_minus_rad: 0.3268998665637016
alpha_rad:
  stance_hip:
  - -0.8484072650938866
  - -0.7483189821669207
  - -0.626714491662917
  - -0.407100130545267
  - -0.2991161234115066
  - -0.21473259578448192
  - -0.15259431767900236
  stance_knee:
  - 0.5133359803798034
  - 0.5003400062578759
  - 0.4083657125053697
  - 0.15396653751090855
  - 0.08183354310659807
  - 0.1278980525312018
  - 0.25905611625235075
  swing_hip:
  - -0.15259431767900236
  - -0.13244401428168168
  - -0.24219678050387106
  - -0.6598239539250645
  - -0.8684530847640642
  - -0.899106116079912
  - -0.8484072650938866
  swing_knee:
  - 0.25905611625235075
  - 0.4155100611808483
  - 0.6358448275062035
  - 0.9954217786233923
  - 0.8543537650401694
  - 0.7065326077443866
  - 0.5133359803798034
figures:
  speed_mps: 1.0000000051081919
  step_length_m: 0.43999999843636883
  step_period_s: 0.43999999618876445
  delta_zero_sq: 0.5729418840179359
  exists: true
  stable: true
  cost_J: 1930.169223804024
  peak_torque_nm: 52.878262929475646
  min_normal_force_n: 88.95033613176167
  max_friction_ratio: 0.4272209724535224
  sigma_minus: 32.1855272851659
  v_zero_minus: -221.19649498447365
  v_zero_max: 88.23435974872272
  min_theta_dot_rps: 1.1104131603248861
  min_mid_step_clearance_m: 0.05875153974557723
  min_knee_rad: 0.15175079102209588
  max_knee_rad: 0.8010325095304286
  impact_normal_impulse_ns: 26.264713833499588
  impact_friction_ratio: 0.4999999919946655
  touchdown_velocity_z_mps: -0.6924591566551478
  liftoff_velocity_z_mps: 0.7675835885828101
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
