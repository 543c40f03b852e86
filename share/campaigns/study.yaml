# The study: four surface conditions at mu_s = 1 (mu_r = 0, 0.3, 0.5 and the sin4 texture with
# the min rule), phi = 0.60 ... 0.82 in steps of 0.02 at sigma~ = 1, 2, 5, 10, 20, 50, 100
# (sigma~ = sigma/sigma0, sigma0 = F0/(6 pi a_s)), N = 256, one seed on the grid:
# 4 x 12 x 7 = 336 runs. Near each (surface, sigma~)'s jamming point phi_J (the lowest grid phi
# that jammed) the refine: rule adds phi in steps of 0.01 down to phi_J - 0.04, a second seed
# for every phi within 0.03 of phi_J, and at sigma~ = 100 the three phi just below phi_J at
# N = 1024 (finite size), each group once its own grid runs have finished.
#   build/thicken campaign share/campaigns/study.yaml run -campaign_jobs 1   # resumable
# (the time series keeps every 10th step: ~2-15 MB per run; -campaign_dir puts the runs
# elsewhere than ./study)
#   build/thicken campaign share/campaigns/study.yaml status
#   build/thicken campaign share/campaigns/study.yaml slurm                  # SLURM job array
#   build/thicken sweep study -sweep_output docs/validation && build/thicken plot docs/validation
#
# Cost, from `thicken bench -N 256 -bench_steps 400 -bench_warmup_strain 0.3` (one core of the
# 2-core development machine, 2026-12-25): 0.22-0.35 ms per step everywhere; steps per unit
# strain 2.7e3 (phi 0.60, sigma~ 1, mu_r 0) -> 0.6 s per strain; 7.8e3 (0.70, 10, mu_r 0.3)
# -> 2.3 s; 9.8e3 (0.76, 1, mu_r 0) -> 3.2 s; 5.5e4-7.6e4 close to jamming (0.80, 1, mu_r 0;
# 0.78, 5, mu_r 0; 0.74, 20, mu_r 0.5) -> 17-24 s; jammed states stop within seconds (0.80, 100,
# mu_r 0 and 0.82, 1, mu_r 0 jammed in the warm-up). Per (surface, sigma~) scan of 12 phi:
# ~6 states far from jamming x 12 strain x 2 s + ~2 near it x 12 x 20 s + ~4 jammed x 10 s
# = ~660 s, so the grid is 28 x 660 s = 5.1 core-hours at strain 12; the refinement ~3 phi x
# 12 x 20 s per scan (5.6 h), the second seeds ~2 flowing near jamming per scan (3.7 h), and
# the 12 runs at N = 1024 (about 5 x the cost per step) ~4 h: ~18 core-hours in all at strain
# 12. That is above the ~15 core-hours this campaign may take, so it runs to strain 6 (steady
# state from 2, a window of 4 strain units): ~9-10 core-hours. Raising -strain below continues
# every finished run from its checkpoint.
dir: study
surfaces:
  mu_r0: {mu_r: 0}
  mu_r0.3: {mu_r: 0.3}
  mu_r0.5: {mu_r: 0.5}
  textured: {mu_r_texture: sin4, friction_rule: min}
phi: [0.60, 0.62, 0.64, 0.66, 0.68, 0.70, 0.72, 0.74, 0.76, 0.78, 0.80, 0.82]
stress: [1, 2, 5, 10, 20, 50, 100]
seeds: [1]
N: 256
mu_s: 1
strain: 6
steady_from: 2
snapshot_every: 0.5
timeseries_every: 10
checkpoint_every_strain: 1
refine:
  below: 0.04
  step: 0.01
  seeds: [2]
  seeds_within: 0.03
  finite_size: {N: 1024, stress: 100, points: 3}
