# RABBIT gait (rabbit_control.hzd.gait). Coefficients in rad.
schema: rabbit_gait/1
name: walk_0p90
model_fingerprint: e223270b4d4fd329
bezier_degree: 6
theta_plus_rad: -0.23064487966543074
theta_minus_rad: 0.3108755488426207
alpha_rad:
  stance_hip:
  - -0.7191381579515497
  - -0.617602405155253
  - -0.49724109054158644
  - -0.2801253603556815
  - -0.18627687096702125
  - -0.11210513930909034
  - -0.06081373396813661
  stance_knee:
  - 0.4933858507640783
  - 0.4628381115597643
  - 0.3663855365784003
  - 0.13154037141720373
  - 0.07580708849587676
  - 0.12811040668025206
  - 0.2597778598133551
  swing_hip:
  - -0.06081373396813661
  - -0.04920855133206012
  - -0.14912414462324425
  - -0.5378604847923064
  - -0.7410453249682158
  - -0.7667009974453606
  - -0.7191381579515497
  swing_knee:
  - 0.2597778598133551
  - 0.416511939699536
  - 0.6332741696413255
  - 1.0027940972894913
  - 0.8488090899628848
  - 0.6923724997488274
  - 0.4933858507640783
figures:
  speed_mps: 0.8999999992695832
  step_length_m: 0.4200000002235497
  step_period_s: 0.46666666729378986
  delta_zero_sq: 0.5946736426155432
  exists: true
  stable: true
  cost_J: 1413.2432842986213
  peak_torque_nm: 42.52853506795636
  min_normal_force_n: 118.54264602392377
  max_friction_ratio: 0.3796525690501418
  sigma_minus: 29.4618305038474
  v_zero_minus: -175.91152898526926
  v_zero_max: 90.52051119891715
  min_theta_dot_rps: 0.9903284147058284
  min_mid_step_clearance_m: 0.0593897221650595
  min_knee_rad: 0.14454057391369082
  max_knee_rad: 0.7975324685037785
  impact_normal_impulse_ns: 24.146813991072612
  impact_friction_ratio: 0.5000000010139237
  touchdown_velocity_z_mps: -0.6285655882392078
  liftoff_velocity_z_mps: 0.7055684625846095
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
