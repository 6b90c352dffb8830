description: "seed: pushes fore and aft -- a 0.1 s horizontal hip push during step 8 at phases s = 0.1, 0.5, 0.9, forward and backward, magnitude sweep"
seed: 1304
steps: 16
settle_steps: 4
pushes:
  - {step: 8, s: {grid: [0.1, 0.5, 0.9]}, force_n: {grid: [-200.0, -120.0, -60.0, 60.0, 120.0, 200.0]}, duration_s: 0.1}
size: push0_force_n
