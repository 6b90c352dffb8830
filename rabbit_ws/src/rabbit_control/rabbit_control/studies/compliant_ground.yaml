description: "compliant ground (Hunt-Crossley), stiffness 1e5 to 5e6 N/m^n and friction coefficient 0.4 to 0.8; the controller assumes rigid ground"
seed: 1305
runs: 8
steps: 16
settle_steps: 4
fixed: {ground: compliant}
parameters:
  compliant_stiffness_n_per_m_n: {choice: [100000.0, 500000.0, 1000000.0, 5000000.0]}
  friction_coefficient: {uniform: [0.4, 0.8]}
size: friction_coefficient
