#!/bin/bash
# Weak scaling: `thicken bench -bench_scaling weak` on 1, 2, 4, ..., P ranks with -N particles
# per rank (10^4 by default), tabulated into <NAME>.tsv by jobscripts/strong-scaling.slurm,
# whose settings (THICKEN_HOME, THICKEN, RANKS, LAUNCH, STEPS, WARMUP, DRY_RUN) apply. Memory:
# kB_per_particle in the table (7-10 kB per particle at 10^4-10^5 particles on one or two ranks,
# docs/performance.md), so 10^6 particles need about 10 GB over the job.
#
#   sbatch --ntasks=64 --export=ALL,NAME=weak-1e4 weak-scaling.slurm
#   DRY_RUN=1 bash weak-scaling.slurm     # prints the command instead of running it
#
#SBATCH --job-name=thicken-weak
#SBATCH --ntasks=64
#SBATCH --cpus-per-task=1
#SBATCH --exclusive
#SBATCH --time=02:00:00
#SBATCH --output=%x-%j.out

set -u
THICKEN_HOME=${THICKEN_HOME:-$HOME/thicken}
export MODE=weak
export NAME=${NAME:-weak-scaling}
export ARGS=${ARGS:--N 10000 -phi 0.76 -stress_unit F0/a_s -stress 50 -mu_r 0.3}
exec bash "$THICKEN_HOME/jobscripts/strong-scaling.slurm"
