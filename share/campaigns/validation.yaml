# An earlier validation campaign: mu_s = 1 and four surface conditions (those of
# share/examples/*.yaml), phi = 0.60 ... 0.82 in steps of 0.02, sigma a_s/F0 = 1, 10, 100
# (stress_unit: F0/a_s below; sigma~ = 6 pi, 60 pi, 600 pi in sigma0), one seed:
# 4 x 12 x 3 = 144 runs, plus a finite-size check. The first pass (2026-12-16) ran phi >= 0.70
# only and found every rolling-friction surface jammed from phi = 0.70-0.72 at N = 128, so
# phi = 0.60-0.68 were added to bracket their jamming points. Strain 2 (steady state from 0.5)
# keeps the whole campaign near 2.5 core-hours; raise -strain (the campaign then continues the
# finished runs from their checkpoints) or add values of phi for a finer grid.
#   build/thicken campaign share/campaigns/validation.yaml run      # local, 2 at a time on 2 cores
#   build/thicken campaign share/campaigns/validation.yaml status
#   build/thicken campaign share/campaigns/validation.yaml slurm    # or as a SLURM job array
# Runs go to validation/<surface>/phi<phi>_s<stress>_seed1 (docs/user-guide.md, "Campaigns").
#
# N = 128 was chosen so that the whole campaign fits in a few hours on 2 cores (first sized
# for strain 3 and 9 values of phi, the estimate below; 2/3 of the strain and 7/9 of the phi
# values bring it to ~2 core-hours). Measured on the 2-core development machine (2026-12-16,
# shared, load average 3-7, N = 128, strain 0.1 each, `nice`):
#   phi 0.72 sigma 10 textured   1.9 ms/step   6.4e3 steps/strain   ->  12 s per unit strain
#   phi 0.76 sigma 10 mu_r 0     1.8 ms/step  10.9e3 steps/strain   ->  20 s
#   phi 0.76 sigma 1  mu_r 0.3   2.5 ms/step  19.9e3 steps/strain   ->  49 s
#   phi 0.80 sigma 1  mu_r 0     2.4 ms/step  60e3 steps/strain, rising  -> 150 s
#   phi 0.78 sigma 10 mu_r 0.3   jammed at strain 0.055 after 5 s
# and at N = 100: jammed after 3 s (phi 0.80 sigma 10 textured), 8 s (0.82, 100, mu_r 0.5),
# 44 s (0.78, 100, mu_r 0); N = 512, phi 0.76, sigma 10, mu_r 0: 6.1 ms/step, 8.3e3 steps/strain.
# Estimate for strain 3: phi <= 0.74, 36 runs x ~45 s = 0.45 h; phi 0.76/0.77, 24 runs x ~105 s
# = 0.7 h; phi >= 0.78 at sigma 1, 16 runs x <= 450 s = 2 h; phi >= 0.78 at sigma 10/100,
# 32 runs that mostly jam within a minute = 0.3 h; the N = 512 run ~0.1 h. Total ~3.5 core-
# hours, ~1.8 h of wall time with 2 runs at a time. The dense sigma = 1 runs are the uncertain
# part (their steps per strain grow as they approach jamming): allow up to ~3 h.
surfaces:
  mu_r0: {mu_r: 0}
  mu_r0.3: {mu_r: 0.3}
  mu_r0.5: {mu_r: 0.5}
  textured: {mu_r_texture: sin4, friction_rule: min}
phi: [0.60, 0.62, 0.64, 0.66, 0.68, 0.70, 0.72, 0.74, 0.76, 0.78, 0.80, 0.82]
stress: [1, 10, 100]
stress_unit: F0/a_s           # these stresses are sigma a_s/F0 (superseded by study.yaml)
seeds: [1]
N: 128
mu_s: 1
strain: 2
steady_from: 0.5
snapshot_every: 0.25
checkpoint_every_strain: 0.5
extra:
  # Finite size: phi 0.76, sigma 10, mu_r 0 at N = 512 next to the grid run at N = 128. (mu_r 0
  # rather than 0.3: at mu_r 0.3 this state shear-jammed within strain 0.2 at N = 100 and 400.)
  - {surface: mu_r0, phi: 0.76, stress: 10, N: 512}
