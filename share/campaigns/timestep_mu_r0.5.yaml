# Time-step and stiffness convergence at the study's top stress sigma~ = 100 (docs/numerics.md,
# "Time-step and stiffness convergence"): the dense flowing state phi = 0.66, mu_r = 0.5 (N = 256,
# mu_s = 1; at phi = 0.70 one seed of four jammed at strain 3.3), with the default step and stiffness
# (disp_max 1e-3, k_n = 2e5 x max(sigma~/(6 pi), 1) = 1.061e6 at sigma~ = 100), twice and half
# and a quarter of disp_max, and twice, half and a quarter of the stiffness; then the implicit contact
# springs (-contact_springs implicit) at the default, twice and half disp_max; 4 seeds x strain 8
# (steady from 1) each.
# A "surface" here is one numerical setting.
#   build/thicken campaign share/campaigns/timestep_mu_r0.5.yaml run
#   build/thicken sweep timestep_mu_r0.5 -sweep_output timestep_mu_r0.5/sweep   # points.csv: eta_r per setting
dir: timestep_mu_r0.5
surfaces:  # in the order they run: the quarter step, the costliest, last
  r0.5_base: {mu_r: 0.5}
  r0.5_disp2x: {mu_r: 0.5, disp_max: 0.002}
  r0.5_disp0.5x: {mu_r: 0.5, disp_max: 0.0005}
  r0.5_kn2x: {mu_r: 0.5, kn: 2122065.9}
  r0.5_kn0.5x: {mu_r: 0.5, kn: 530516.5}
  r0.5_kn0.25x: {mu_r: 0.5, kn: 265258.2}
  r0.5_disp0.25x: {mu_r: 0.5, disp_max: 0.00025}
  r0.5_implicit: {mu_r: 0.5, contact_springs: implicit}
  r0.5_implicit_disp2x: {mu_r: 0.5, contact_springs: implicit, disp_max: 0.002}
  r0.5_implicit_disp0.5x: {mu_r: 0.5, contact_springs: implicit, disp_max: 0.0005}
phi: [0.66]
stress: [100]
seeds: [1, 2, 3, 4]
N: 256
mu_s: 1
strain: 8
steady_from: 1
snapshot_every: 1
timeseries_every: 10
checkpoint_every_strain: 2
