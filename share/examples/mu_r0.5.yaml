# Surface condition "mu_r0.5" of the study (model.md §9): mu_s = 1, uniform rolling friction mu_r = 0.5.
# Run: build/thicken run -options_file_yaml share/examples/mu_r0.5.yaml [-phi ... -stress ...]
N: 400
phi: 0.76
stress: 10
mu_s: 1
mu_r: 0.5
strain: 12
steady_from: 2
snapshot_every: 0.5
output: mu_r0.5
