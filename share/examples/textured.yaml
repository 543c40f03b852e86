# Surface condition "textured" of the study (model.md §9): mu_s = 1, rolling friction textured mu_r(theta) = (sin 4 theta + 1)/2, min rule.
# Run: build/thicken run -options_file_yaml share/examples/textured.yaml [-phi ... -stress ...]
N: 400
phi: 0.76
stress: 10
mu_s: 1
mu_r_texture: sin4
friction_rule: min
strain: 12
steady_from: 2
snapshot_every: 0.5
output: textured
