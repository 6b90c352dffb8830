# RABBIT — the one parameter file of the robot.
#
# Every physical number of the project comes from here; the URDF, the Pinocchio
# model, the plant, the estimator, the controller and the gait designer all derive
# from it (rabbit_description.parameters.load_parameters). Each entry carries its
# value, its unit in the key name and its source.
#
# Sources:
#   seed   Chevallereau, Abba, Aoustin, Plestan, Westervelt, Canudas-de-Wit, Grizzle,
#          "RABBIT: A Testbed for Advanced Control Theory", IEEE Control Systems
#          Magazine 23(5), Oct. 2003.
#   IJRR   Westervelt, Buche, Grizzle, "Experimental validation of a framework for the
#          design of controllers that induce stable walking in planar bipeds",
#          Int. J. Robotics Research 23(6), 2004, Table 1.
#   RUN05  Chevallereau, Westervelt, Grizzle, "Asymptotically stable running for a
#          five-link, four-actuator, planar bipedal robot", IJRR 24(6), 2005, Table I.
#   assumed  not published; the value is our choice and says why.
#
# Conventions (used everywhere in the project; see README "Conventions"):
#   world x forward, z up, motion in the x-z plane; every angle is a rotation about
#   +y (right-hand rule), so a positive torso pitch leans the torso forward, a positive
#   hip angle swings the femur backward relative to the torso, and a positive knee
#   angle flexes the knee (tibia backward relative to the femur). All angles zero is
#   the upright pose with both legs straight under the hip.

schema: rabbit_parameters/1

links:
  torso:
    length_m:    {value: 0.625, source: "seed Table 2"}
    mass_kg:     {value: 12.0,  source: "seed Table 2"}
    inertia_kgm2: {value: 1.33, source: "seed Table 2; RUN05 Table I (about the link's centre of mass)"}
    com_from_hip_m: {value: 0.24, source: "IJRR Table 1 (above the hip, along the torso)"}
  femur:
    length_m:    {value: 0.4,  source: "seed Table 2"}
    mass_kg:     {value: 6.8,  source: "seed Table 2"}
    inertia_kgm2: {value: 0.47, source: "seed Table 2; RUN05 Table I (about the link's centre of mass)"}
    com_from_proximal_m: {value: 0.11, source: "IJRR Table 1 (below the hip; printed 1.11, a misprint for 0.11)"}
  tibia:
    length_m:    {value: 0.4,  source: "seed Table 2"}
    mass_kg:     {value: 3.2,  source: "seed Table 2"}
    inertia_kgm2: {value: 0.20, source: "seed Table 2; RUN05 Table I (about the link's centre of mass)"}
    com_from_proximal_m: {value: 0.24, source: "IJRR Table 1 (below the knee)"}

actuators:
  gear_ratio:             {value: 50.0,    source: "seed Table 1 (harmonic drive 1/50)"}
  rotor_inertia_kgm2:     {value: 3.32e-4, source: "IJRR Table 1 (motor side)"}
  # reflected to the joint = rotor_inertia * gear_ratio^2 = 0.83 kg m^2; modelled as
  # joint armature (the rotor's gyroscopic coupling with the link carrying the motor is
  # neglected, as in IJRR).
  torque_limit_nm:        {value: 150.0, source: "IJRR (actuator peak torque)"}
  hip_viscous_friction_nms:  {value: 16.5,  source: "IJRR Table 1 (F_v, hip)"}
  hip_coulomb_friction_nm:   {value: 15.0,  source: "IJRR Table 1 (F_s, hip)"}
  knee_viscous_friction_nms: {value: 5.48,  source: "IJRR Table 1 (F_v, knee)"}
  knee_coulomb_friction_nm:  {value: 8.84,  source: "IJRR Table 1 (F_s, knee)"}

joint_limits:
  hip_min_rad:  {value: -2.6, source: "assumed (the femur clears the torso; no published stop)"}
  hip_max_rad:  {value: 2.6,  source: "assumed"}
  knee_min_rad: {value: 0.0,  source: "assumed (the knee does not hyperextend)"}
  knee_max_rad: {value: 2.0,  source: "assumed"}

sensors:
  sample_period_s:              {value: 0.0015, source: "seed (dSPACE DS1103, 1.5 ms, 667 Hz)"}
  joint_encoder_counts_per_rev: {value: 8192,   source: "seed Table 1 (Ideacod CHM 506, absolute, on the joint)"}
  motor_encoder_counts_per_rev: {value: 250,    source: "seed Table 1 (Parvex C4, incremental, on the motor shaft)"}
  torso_encoder_counts_per_rev: {value: 8192,   source: "assumed (seed: torso angle w.r.t. the vertical of the bar; resolution not given, taken as the joints')"}
  boom_encoder_counts_per_rev:  {value: 20000,  source: "assumed (seed Table 1: Ideacod GHM5 incremental on the tower; 5000 lines x4 quadrature)"}
  boom_radius_m:                {value: 3.0,    source: "seed (the 3-m bar of the walking experiments)"}
  boom_pivot_height_m:          {value: 0.8,    source: "assumed (bar pivot at the upright hip height, so boom pitch 0 = hip at 0.80 m)"}

ground:
  friction_coefficient: {value: 0.6,  source: "FROST rabbit example; RSS 2005 (0.6-0.7 used in gait design)"}
  gravity_mps2:         {value: 9.81, source: "standard"}
