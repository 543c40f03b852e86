dir: fz
surfaces:
  smooth: {mu_r: 0}
  rough: {mu_r: 0.3, mu_s: 1}
phi: [0.70, 0.74]
stress: [1, 10]
seeds: 2
N: 64
strain: 0.05
checkpoint_every_strain: 0.025
