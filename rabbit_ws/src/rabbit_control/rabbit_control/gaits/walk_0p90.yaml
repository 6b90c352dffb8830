# RABBIT gait (rabbit_control.hzd.gait). Coefficients in rad.
schema: rabbit_gait/1
name: walk_0p90
model_fingerprint: e223270b4d4fd329
bezier_degree: 6
theta_plus_rad: -0.230645528544349
theta_minus_rad: 0.31087428456315674
alpha_rad:
  stance_hip:
  - -0.719133588546434
  - -0.6175971250522239
  - -0.49724278117319853
  - -0.28010711868515265
  - -0.18627478319159896
  - -0.1121002767523472
  - -0.0608087915936624
  stance_knee:
  - 0.4933745027798477
  - 0.4628257448752133
  - 0.366376541271915
  - 0.13152235930362574
  - 0.07579966170051437
  - 0.12809734175665657
  - 0.2597645350893159
  swing_hip:
  - -0.0608087915936624
  - -0.04920339724189479
  - -0.1491243371536722
  - -0.537837905508429
  - -0.7410408627828338
  - -0.7666973440196128
  - -0.719133588546434
  swing_knee:
  - 0.2597645350893159
  - 0.41649809796286685
  - 0.6332508808447657
  - 1.002779778697747
  - 0.8487877055790997
  - 0.6923578606175129
  - 0.4933745027798477
figures:
  speed_mps: 0.8999999999942404
  step_length_m: 0.42000000001482113
  step_period_s: 0.46666666668612106
  delta_zero_sq: 0.5946791343422884
  exists: true
  stable: true
  cost_J: 1413.2432929098848
  peak_torque_nm: 42.52831762652583
  min_normal_force_n: 118.54303927034505
  max_friction_ratio: 0.3796483107930198
  sigma_minus: 29.461770572068314
  v_zero_minus: -175.90842990306282
  v_zero_max: 90.5217238911443
  min_theta_dot_rps: 0.9903312420630809
  min_mid_step_clearance_m: 0.05938734248538452
  min_knee_rad: 0.14452864426663753
  max_knee_rad: 0.7975147994472302
  impact_normal_impulse_ns: 24.146577337901384
  impact_friction_ratio: 0.500000000072774
  touchdown_velocity_z_mps: -0.6285496734884181
  liftoff_velocity_z_mps: 0.7055630072745002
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
