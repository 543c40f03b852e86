# shellcheck shell=bash
# Shell functions shared by run.slurm and sweep.slurm (sourced, not run): start or continue a
# thicken run, forward SLURM's warning signal to it, and resubmit the job when thicken asks.
#
# thicken's exit status (docs/user-guide.md, "Long runs"):
#   0   completed (or jammed): nothing more to do
#   75  stopped by SIGTERM/SIGUSR1 after writing <name>.chk.h5: continue with -restart
#   3   numerical fault (the last good checkpoint is kept); 1, 2: errors in the input
#   74  the run file or a checkpoint could not be written (disk full): not resubmitted; make
#       room, then submit again (it continues from the checkpoint)
#
# Variables read here (set them in the jobscript or with sbatch --export):
#   THICKEN        the thicken executable
#   LAUNCH         command put in front of it, e.g. "srun -n 1"; empty: run it directly
#   RESUBMITS      how many times this run has been resubmitted already (set by resubmit)
#   MAX_RESUBMITS  stop resubmitting after this many (a guard against endless loops)
#   DRY_RUN        when set: print the thicken and sbatch commands instead of running them;
#                  the pretended thicken status is DRY_RUN_STATUS (default 75, "interrupted")

# run_thicken NAME [thicken run options...]
# Runs `thicken run OPTIONS -output NAME`, or `... -restart NAME.chk.h5` when a checkpoint of
# NAME exists (thicken falls back to NAME.chk.prev.h5 by itself). Returns thicken's status.
run_thicken() {
  local name=$1
  shift
  local restart=()
  if [[ -e $name.chk.h5 || -e $name.chk.prev.h5 ]]; then
    restart=(-restart "$name.chk.h5")
    echo "thicken-job: continuing $name from its checkpoint"
  fi
  if [[ -n ${DRY_RUN:-} ]]; then
    echo "thicken-job: would run: $LAUNCH $THICKEN run $* -output $name ${restart[*]+${restart[*]}}"
    return "${DRY_RUN_STATUS:-75}"
  fi
  # $LAUNCH is split into words on purpose ("srun -n 1").
  # shellcheck disable=SC2086
  # ${a[@]+...}: an empty array under `set -u` in bash < 4.4.
  $LAUNCH "$THICKEN" run "$@" -output "$name" ${restart[@]+"${restart[@]}"} &
  local pid=$!
  # With --signal=B:USR1@300 SLURM signals this shell only: pass the signal on. A trapped
  # signal makes `wait` return early, so wait again until thicken itself has exited.
  # Under a launcher (mpiexec, srun) SIGTERM would abort the job step: pass SIGUSR1 instead,
  # which the launcher forwards to every rank (they checkpoint at the same step, exit 75).
  local forwarded term_as=TERM
  [[ -n "$LAUNCH" ]] && term_as=USR1
  trap 'forwarded=1; kill -USR1 "$pid" 2>/dev/null' USR1
  trap 'forwarded=1; kill -"$term_as" "$pid" 2>/dev/null' TERM
  local status
  while :; do
    forwarded=0
    wait "$pid"
    status=$?
    ((forwarded)) || break
  done
  trap - USR1 TERM
  return "$status"
}

# resubmit_if_interrupted STATUS SBATCH_ARGS...
# On status 75 submits `sbatch SBATCH_ARGS...` (the same job again, which then restarts from
# the checkpoint) and returns 0; otherwise returns STATUS. Exported variables go along.
resubmit_if_interrupted() {
  local status=$1
  shift
  if ((status == 0)); then
    echo "thicken-job: the run is finished"
    return 0
  fi
  if ((status != 75)); then
    echo "thicken-job: thicken failed with status $status; not resubmitting" >&2
    return "$status"
  fi
  local count=${RESUBMITS:-0}
  if ((count >= ${MAX_RESUBMITS:-50})); then
    echo "thicken-job: interrupted, but already resubmitted $count times (MAX_RESUBMITS); stopping" >&2
    return "$status"
  fi
  export RESUBMITS=$((count + 1))
  echo "thicken-job: interrupted with a checkpoint; resubmitting (resubmission $RESUBMITS)"
  if [[ -n ${DRY_RUN:-} ]]; then
    echo "thicken-job: would submit: sbatch $*"
    return 0
  fi
  sbatch "$@"
}
