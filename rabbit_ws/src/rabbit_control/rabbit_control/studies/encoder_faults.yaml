description: "encoder faults: torso encoder bias and drift (seed: a drifting torso encoder), joint noise, lost samples, lost motor counts"
seed: 1307
runs: 8
steps: 16
settle_steps: 4
parameters:
  fault_bias_rad[0]: {uniform: [-0.03, 0.03]}
  fault_drift_rad_s[0]: {uniform: [-0.005, 0.005]}
  fault_noise_rad[1]: {uniform: [0.0, 0.002]}
  fault_lost_sample_every: {choice: [0, 50, 100]}
  fault_lost_count_joint: {choice: [none, left_knee, right_hip]}
  fault_lost_counts: {choice: [0, 10, 50]}
  fault_lost_count_at_s: {uniform: [1.0, 3.0]}
size: "fault_bias_rad[0]"
