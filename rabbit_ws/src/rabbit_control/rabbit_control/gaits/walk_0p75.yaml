# RABBIT gait (rabbit_control.hzd.gait). Coefficients in rad.
schema: rabbit_gait/1
name: walk_0p75
model_fingerprint: e223270b4d4fd329
bezier_degree: 6
theta_plus_rad: -0.21674411879294758
theta_minus_rad: 0.2837995898019862
alpha_rad:
  stance_hip:
  - -0.5667493543188586
  - -0.4622685978529774
  - -0.346676853887996
  - -0.1354051146494121
  - -0.06388927549859547
  - -0.005708338094832215
  - 0.030912935388568513
  stance_knee:
  - 0.4463803829812578
  - 0.3897678941184816
  - 0.287530356656822
  - 0.08612479161493349
  - 0.05596815180790912
  - 0.11896460600823625
  - 0.2521432207562711
  swing_hip:
  - 0.030912935388568513
  - 0.03093325064315823
  - -0.05579869399711761
  - -0.4047977281711209
  - -0.5977561506218144
  - -0.6126607805927509
  - -0.5667493543188586
  swing_knee:
  - 0.2521432207562711
  - 0.4098302994751527
  - 0.6196841702905586
  - 1.0039551314298423
  - 0.8174239718002372
  - 0.64800988083783
  - 0.4463803829812578
figures:
  speed_mps: 0.7500000010809398
  step_length_m: 0.38999999981131933
  step_period_s: 0.5199999989989742
  delta_zero_sq: 0.6331444394946679
  exists: true
  stable: true
  cost_J: 815.2717934724704
  peak_torque_nm: 29.290329307782375
  min_normal_force_n: 160.5569146877054
  max_friction_ratio: 0.33265712866362734
  sigma_minus: 25.361089610049007
  v_zero_minus: -117.97797230081305
  v_zero_max: 91.84076824743937
  min_theta_dot_rps: 0.8070506185229893
  min_mid_step_clearance_m: 0.05778816572265855
  min_knee_rad: 0.12095726091735665
  max_knee_rad: 0.7765031444467523
  impact_normal_impulse_ns: 20.780346717398643
  impact_friction_ratio: 0.49999999895278624
  touchdown_velocity_z_mps: -0.5194636708983765
  liftoff_velocity_z_mps: 0.6125773432132695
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
