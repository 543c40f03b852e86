surfaces:
  tex: {mu_r_texture: sin4, friction_rule: min}
phi: [0.72]
stress: [5]
seeds: [3, 4]
strain: 1
extra:
  - {surface: tex, phi: 0.76, stress: 20, N: 100}
  - {surface: tex, phi: 0.75, stress: 2, seed: 9, name: one}
