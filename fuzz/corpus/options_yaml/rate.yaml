shear_rate: 2
mu_r_texture: sin4
friction_rule: geometric
integrator: euler
seed: 7
ksp_type: cg
