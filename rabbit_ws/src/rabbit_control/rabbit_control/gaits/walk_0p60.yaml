# RABBIT gait (rabbit_control.hzd.gait). Coefficients in rad.
schema: rabbit_gait/1
name: walk_0p60
model_fingerprint: e223270b4d4fd329
bezier_degree: 6
theta_plus_rad: -0.20156473496217456
theta_minus_rad: 0.25880578876283455
alpha_rad:
  stance_hip:
  - -0.4469597429349309
  - -0.3380871154483348
  - -0.22729967949850818
  - -0.016111091051550747
  - 0.0353515984771116
  - 0.07462242212990619
  - 0.09438916822160826
  stance_knee:
  - 0.4092023326103796
  - 0.3175275303740345
  - 0.20010112465597626
  - 0.03879400481163293
  - 0.033011300196963564
  - 0.10981748175575784
  - 0.24724555774731954
  swing_hip:
  - 0.09438916822160826
  - 0.07835986415134225
  - -0.004264449952244072
  - -0.3152133543923632
  - -0.49028725499671233
  - -0.4927267435057553
  - -0.4469597429349309
  swing_knee:
  - 0.24724555774731954
  - 0.4093783012864548
  - 0.6227898339496012
  - 1.0744760886409825
  - 0.8227457793308653
  - 0.6269314872285958
  - 0.4092023326103796
figures:
  speed_mps: 0.5999999997795133
  step_length_m: 0.36000000001527144
  step_period_s: 0.600000000245939
  delta_zero_sq: 0.668068748940574
  exists: true
  stable: true
  cost_J: 414.56994398546067
  peak_torque_nm: 17.558570101778635
  min_normal_force_n: 196.1621844752755
  max_friction_ratio: 0.29866227566566744
  sigma_minus: 21.504058869527466
  v_zero_minus: -76.74657934656054
  v_zero_max: 88.86772032530313
  min_theta_dot_rps: 0.6238091573889394
  min_mid_step_clearance_m: 0.062261359143393036
  min_knee_rad: 0.0916106132548031
  max_knee_rad: 0.7946042611073149
  impact_normal_impulse_ns: 17.886392301371192
  impact_friction_ratio: 0.5000000000575243
  touchdown_velocity_z_mps: -0.43800785730276864
  liftoff_velocity_z_mps: 0.5325687070970851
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
