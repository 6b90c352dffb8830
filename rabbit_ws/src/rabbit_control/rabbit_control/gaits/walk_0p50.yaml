# RABBIT gait (rabbit_control.hzd.gait). Coefficients in rad.
schema: rabbit_gait/1
name: walk_0p50
model_fingerprint: e223270b4d4fd329
bezier_degree: 6
theta_plus_rad: -0.19290301599354073
theta_minus_rad: 0.24110462369401656
alpha_rad:
  stance_hip:
  - -0.39532145703198607
  - -0.2812950704633703
  - -0.17625608509651353
  - 0.040605840907257405
  - 0.07640536394165491
  - 0.09861519287698148
  - 0.10451256921260416
  stance_knee:
  - 0.38589943934155013
  - 0.26751876179840034
  - 0.13646273802190478
  - 0.006157243821749533
  - 0.016209026658992227
  - 0.10842241547639797
  - 0.25424666622748426
  swing_hip:
  - 0.10451256921260416
  - 0.07482413478589124
  - -0.015327768850789859
  - -0.3167075233641339
  - -0.45976838609452036
  - -0.44724336520552993
  - -0.39532145703198607
  swing_knee:
  - 0.25424666622748426
  - 0.42648610595199943
  - 0.6520214818232921
  - 1.1785066737990708
  - 0.8349632490792332
  - 0.6154730805960682
  - 0.38589943934155013
figures:
  speed_mps: 0.5000000010876297
  step_length_m: 0.339999999861367
  step_period_s: 0.6799999982435576
  delta_zero_sq: 0.6834050099527611
  exists: true
  stable: true
  cost_J: 250.570739400157
  peak_torque_nm: 14.546531020909185
  min_normal_force_n: 212.28074719866885
  max_friction_ratio: 0.2775694638957847
  sigma_minus: 19.16106810698455
  v_zero_minus: -58.11837616399087
  v_zero_max: 84.50259172961844
  min_theta_dot_rps: 0.49881912307318077
  min_mid_step_clearance_m: 0.06829774586850546
  min_knee_rad: 0.06916787158984605
  max_knee_rad: 0.8331297895734627
  impact_normal_impulse_ns: 16.441370697989296
  impact_friction_ratio: 0.47744314717934877
  touchdown_velocity_z_mps: -0.4086273865018439
  liftoff_velocity_z_mps: 0.49156902125207486
design:
  speed_mps: 0.5
  step_length_m: 0.34
  step_length_range_m:
  - 0.25
  - 0.5
  name: walk_0p50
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
