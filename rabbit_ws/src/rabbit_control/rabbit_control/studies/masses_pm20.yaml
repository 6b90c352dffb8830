description: "seed: +-20 % parameter errors -- every link's mass and inertia of the plant, per link and per leg, uniform in [0.8, 1.2]; the controller keeps the nominal model"
seed: 1301
runs: 24
steps: 16
settle_steps: 4
parameters:
  plant_mass_scale_torso: {uniform: [0.8, 1.2]}
  plant_mass_scale_left_femur: {uniform: [0.8, 1.2]}
  plant_mass_scale_right_femur: {uniform: [0.8, 1.2]}
  plant_mass_scale_left_tibia: {uniform: [0.8, 1.2]}
  plant_mass_scale_right_tibia: {uniform: [0.8, 1.2]}
  plant_inertia_scale_torso: {uniform: [0.8, 1.2]}
  plant_inertia_scale_left_femur: {uniform: [0.8, 1.2]}
  plant_inertia_scale_right_femur: {uniform: [0.8, 1.2]}
  plant_inertia_scale_left_tibia: {uniform: [0.8, 1.2]}
  plant_inertia_scale_right_tibia: {uniform: [0.8, 1.2]}
size: max_rel_dev
