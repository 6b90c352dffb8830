# RABBIT gait (rabbit_control.hzd.gait). Coefficients in rad.
schema: rabbit_gait/1
name: walk_0p75
model_fingerprint: e223270b4d4fd329
bezier_degree: 6
theta_plus_rad: -0.21670886739097056
theta_minus_rad: 0.2838383850420187
alpha_rad:
  stance_hip:
  - -0.5665543002782243
  - -0.4620701456096684
  - -0.34644713623450507
  - -0.13512746992742652
  - -0.06358149410426556
  - -0.005403639378115124
  - 0.031200045896757872
  stance_knee:
  - 0.44653715674275046
  - 0.38988951958595797
  - 0.2875881177185585
  - 0.08612339759386
  - 0.05595578569953365
  - 0.1189414928571272
  - 0.25212296925876454
  swing_hip:
  - 0.031200045896757872
  - 0.031199016492831307
  - -0.05556381107879235
  - -0.4045758223576953
  - -0.5975287960077392
  - -0.6124541803486336
  - -0.5665543002782243
  swing_knee:
  - 0.25212296925876454
  - 0.40981342905313806
  - 0.6197235553248518
  - 1.0042065761857064
  - 0.8177185915804833
  - 0.6482572777140188
  - 0.44653715674275046
figures:
  speed_mps: 0.7500000013211875
  step_length_m: 0.38999999983234174
  step_period_s: 0.5199999988604324
  delta_zero_sq: 0.6331177257089486
  exists: true
  stable: true
  cost_J: 815.271772644221
  peak_torque_nm: 29.28617655871428
  min_normal_force_n: 160.5595591150789
  max_friction_ratio: 0.3326457468188608
  sigma_minus: 25.361545524129735
  v_zero_minus: -117.99080535846178
  v_zero_max: 91.83713710711376
  min_theta_dot_rps: 0.8070715435356669
  min_mid_step_clearance_m: 0.057824094095256295
  min_knee_rad: 0.12094928939317796
  max_knee_rad: 0.7767167339062453
  impact_normal_impulse_ns: 20.78220603331497
  impact_friction_ratio: 0.49999999911969323
  touchdown_velocity_z_mps: -0.5196462765430574
  liftoff_velocity_z_mps: 0.6126029366670523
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
