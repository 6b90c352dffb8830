description: "contact-switch bounce: chatter for 0 to 20 ms after each contact change, chance 0.5 a sample reads the old state (seeded per run)"
seed: 1306
runs: 8
steps: 16
settle_steps: 4
parameters:
  bounce_s: {uniform: [0.0, 0.02]}
size: bounce_s
