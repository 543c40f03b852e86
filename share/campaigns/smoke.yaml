# A tiny campaign for the tests (tests/regression/test_campaign.cpp) and for trying the
# command: 2 surface conditions x 2 area fractions x 1 stress, N = 64 to strain 0.05.
#   build/thicken campaign share/campaigns/smoke.yaml run -campaign_jobs 2
#   build/thicken campaign share/campaigns/smoke.yaml status
# Runs go to smoke/<surface>/phi<phi>_s<stress>_seed<seed> (dir: below, or -campaign_dir).
dir: smoke
surfaces:
  mu_r0: {mu_r: 0}
  textured: {mu_r_texture: sin4, friction_rule: min}
phi: [0.70, 0.74]
stress: [10]
seeds: [1]
N: 64
mu_s: 1
strain: 0.05
steady_from: 0.02
snapshot_every: 0.025
checkpoint_every_strain: 0.025
