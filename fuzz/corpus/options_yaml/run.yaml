N: 50
phi: 0.74
stress: 10
mu_r: 0.3
strain: 0.04
output: fz
