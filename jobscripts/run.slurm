#!/bin/bash
# One thicken run that outlives the job time limit: SLURM sends SIGUSR1 300 s before the
# limit, thicken finishes its step, writes <NAME>.chk.h5 and exits with status 75, and this
# script resubmits itself; the next job continues with -restart and appends to <NAME>.h5.
#
# Resubmission keeps the options given on the sbatch command line: the job requeues itself
# (`scontrol requeue $SLURM_JOB_ID`: same job id, every option and the original
# environment) when SLURM allows it (Requeue=1 in `scontrol show job`, e.g. sbatch
# --requeue or JobRequeue=1 in slurm.conf). Otherwise it is submitted again with the
# job name, partition, account, QOS, time limit, task and CPU counts and memory read from
# `scontrol show job`, and --export=ALL, which passes on this job's environment (the
# variables of the original --export, RESUBMITS counted up). Other command-line options
# are then lost; put them in the #SBATCH lines. Without scontrol it is a plain `sbatch
# run.slurm`. REQUEUE=no never requeues. Details: thicken-job.sh, docs/user-guide.md.
#
# Submit from the directory where the output should go, e.g.
#   sbatch --export=ALL,NAME=r50,ARGS="-init pk.h5 -stress 50 -mu_r 0.3 -strain 12" run.slurm
# Pass the same ARGS every time: a restart checks them against the checkpoint (only -strain
# may grow). Edit the #SBATCH lines and the site settings below for your cluster.
#
#SBATCH --job-name=thicken
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=24:00:00
#SBATCH --signal=B:USR1@300
#SBATCH --output=%x-%j.out
#SBATCH --open-mode=append

set -u

# ---- site settings: edit or pass with --export ------------------------------------------
THICKEN_HOME=${THICKEN_HOME:-$HOME/thicken}      # the thicken source tree (with build/)
THICKEN=${THICKEN:-$THICKEN_HOME/build/thicken}  # the executable
LAUNCH=${LAUNCH:-}                               # e.g. "srun -n 1"; empty: run directly
MAX_RESUBMITS=${MAX_RESUBMITS:-50}
SCRIPT=${SCRIPT:-$0}                             # this jobscript, resubmitted on status 75
# ---- the run ------------------------------------------------------------------------------
NAME=${NAME:?set NAME, the run name (thicken -output)}
ARGS=${ARGS:-}                                   # thicken run options, without -output

# shellcheck source=thicken-job.sh
source "$THICKEN_HOME/jobscripts/thicken-job.sh" || exit 1
cd "${SLURM_SUBMIT_DIR:-.}" || exit 1

# ARGS is split into words on purpose.
# shellcheck disable=SC2086
run_thicken "$NAME" $ARGS
status=$?
resubmit_if_interrupted "$status" "$SCRIPT"
exit $?
