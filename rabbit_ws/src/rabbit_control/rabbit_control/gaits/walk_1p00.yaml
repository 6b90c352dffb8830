# RABBIT gait (rabbit_control.hzd.gait). Coefficients in rad.
schema: rabbit_gait/1
name: walk_1p00
model_fingerprint: e223270b4d4fd329
bezier_degree: 6
theta_plus_rad: -0.24182407322235916
theta_minus_rad: 0.3268429770283866
alpha_rad:
  stance_hip:
  - -0.8486997648473846
  - -0.7486073053302404
  - -0.6270384196907884
  - -0.4074919642976082
  - -0.2995581327667658
  - -0.21518100946219673
  - -0.153026603844325
  stance_knee:
  - 0.5131178033775792
  - 0.5001473374549766
  - 0.40823599551922707
  - 0.15391216957418388
  - 0.08183611585145319
  - 0.12793650883730362
  - 0.25910558187295146
  swing_hip:
  - -0.153026603844325
  - -0.13285890184001997
  - -0.24257881037338466
  - -0.6602045822248295
  - -0.8688007708989601
  - -0.8994179839004359
  - -0.8486997648473846
  swing_knee:
  - 0.25910558187295146
  - 0.4155750421518322
  - 0.6358413088335891
  - 0.9951482619430445
  - 0.8539997037885726
  - 0.7062123873106467
  - 0.5131178033775792
figures:
  speed_mps: 1.0000000000004012
  step_length_m: 0.4400000000002729
  step_period_s: 0.4400000000000963
  delta_zero_sq: 0.5729745198229913
  exists: true
  stable: true
  cost_J: 1930.1694566542008
  peak_torque_nm: 52.8835228370505
  min_normal_force_n: 88.94045639273361
  max_friction_ratio: 0.4272823265110643
  sigma_minus: 32.18461019443224
  v_zero_minus: -221.16698678360856
  v_zero_max: 88.2413060892846
  min_theta_dot_rps: 1.1103793968571674
  min_mid_step_clearance_m: 0.05871064810786353
  min_knee_rad: 0.1517582633295156
  max_knee_rad: 0.8007800946047805
  impact_normal_impulse_ns: 26.26367656022565
  impact_friction_ratio: 0.5000000000019482
  touchdown_velocity_z_mps: -0.6921924655464692
  liftoff_velocity_z_mps: 0.7676151426904682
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
