#!/bin/bash
# A sweep as a job array: task k runs line k of a table (comments '#' and blank lines do not
# count) with the columns
#   phi  stress  surface
# where surface names share/examples/<surface>.yaml (mu_r0, mu_r0.3, mu_r0.5, textured).
# Run k is called <PREFIX>_<surface>_phi<phi>_s<stress>. A line whose second word starts with
# '-' is a run of a campaign table (written by `thicken campaign FILE slurm`):
#   NAME  -option value ...    (thicken run options; the run is called NAME) Each task restarts itself like
# run.slurm: on SIGUSR1 before the time limit thicken checkpoints and exits 75, and that one
# task is resubmitted (as a one-element array with the same index). Like run.slurm the task
# requeues itself when SLURM allows it, keeping every sbatch option, or else is submitted
# again with the options recovered from `scontrol show job` (job name, partition, account,
# QOS, time limit, tasks, CPUs, memory; the environment with --export=ALL) and
# --array=<index>: see run.slurm and thicken-job.sh.
#
# Submit from the directory where the output should go, e.g.
#   sbatch --array=1-$(grep -cEv '^[[:space:]]*(#|$)' table.txt) \
#          --export=ALL,TABLE=table.txt,EXTRA="-strain 12" sweep.slurm
#
#SBATCH --job-name=thicken-sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=24:00:00
#SBATCH --signal=B:USR1@300
#SBATCH --output=%x-%A_%a.out
#SBATCH --open-mode=append

set -u

# ---- site settings: edit or pass with --export ------------------------------------------
THICKEN_HOME=${THICKEN_HOME:-$HOME/thicken}      # the thicken source tree (with build/)
THICKEN=${THICKEN:-$THICKEN_HOME/build/thicken}  # the executable
EXAMPLES=${EXAMPLES:-$THICKEN_HOME/share/examples}
LAUNCH=${LAUNCH:-}                               # e.g. "srun -n 1"; empty: run directly
MAX_RESUBMITS=${MAX_RESUBMITS:-50}
SCRIPT=${SCRIPT:-$0}                             # this jobscript, resubmitted on status 75
# ---- the sweep ----------------------------------------------------------------------------
TABLE=${TABLE:?set TABLE, the file of lines "phi stress surface"}
PREFIX=${PREFIX:-sweep}
EXTRA=${EXTRA:-}                                 # further thicken run options for every task
TASK=${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=1-<lines>)}

# shellcheck source=thicken-job.sh
source "$THICKEN_HOME/jobscripts/thicken-job.sh" || exit 1
cd "${SLURM_SUBMIT_DIR:-.}" || exit 1

line=$(grep -Ev '^[[:space:]]*(#|$)' "$TABLE" | sed -n "${TASK}p")
read -r -a words <<<"$line"
if [[ ${words[1]:-} == -* ]]; then
  name=${words[0]}
  echo "sweep: task $TASK: campaign run $name"
  # EXTRA is split into words on purpose.
  # shellcheck disable=SC2086
  run_thicken "$name" "${words[@]:1}" $EXTRA
  status=$?
  resubmit_if_interrupted "$status" --array="$TASK" "$SCRIPT"
  exit $?
fi
read -r phi stress surface rest <<<"$line"
if [[ -z ${surface:-} || -n ${rest:-} ]]; then
  echo "sweep: line $TASK of $TABLE is not 'phi stress surface': '$line'" >&2
  exit 2
fi
yaml=$EXAMPLES/$surface.yaml
if [[ ! -r $yaml ]]; then
  echo "sweep: no surface condition '$surface' ($yaml missing)" >&2
  exit 2
fi
name=${PREFIX}_${surface}_phi${phi}_s${stress}
echo "sweep: task $TASK: phi = $phi, stress = $stress, surface = $surface -> $name"

# EXTRA is split into words on purpose.
# shellcheck disable=SC2086
run_thicken "$name" -options_file_yaml "$yaml" -phi "$phi" -stress "$stress" $EXTRA
status=$?
resubmit_if_interrupted "$status" --array="$TASK" "$SCRIPT"
exit $?
