description: "seed: +10 kg on the torso -- a load at the torso's CoM, 0 to 10 kg (grid)"
seed: 1302
steps: 16
settle_steps: 4
parameters:
  plant_torso_extra_mass_kg: {grid: [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]}
size: plant_torso_extra_mass_kg
