description: "seed: friction unmodelled -- the plant's gear friction on, scaled 0.5 to 2, and the controller's friction feed-forward OFF (hzd_controller friction_scale = 0; the controller's config is otherwise nominal)"
seed: 1303
steps: 16
settle_steps: 4
controller: {friction_scale: 0.0}
fixed: {joint_friction: true}
parameters:
  plant_friction_scale: {grid: [0.5, 1.0, 1.5, 2.0]}
size: plant_friction_scale
