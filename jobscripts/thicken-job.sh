# shellcheck shell=bash
# Shell functions shared by run.slurm and sweep.slurm (sourced, not run): start or continue a
# thicken run, forward SLURM's warning signal to it, and continue the job when thicken asks
# (requeue it, or submit it again with its options: "resubmission" below).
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
#   RESUBMITS      how many times this run has been resubmitted already (set by resubmit;
#                  a requeued job counts SLURM_RESTART_COUNT instead)
#   MAX_RESUBMITS  stop resubmitting after this many (a guard against endless loops)
#   REQUEUE        auto (default) or no: whether an interrupted job may requeue itself
#   DRY_RUN        when set: print the thicken command and the requeue or sbatch command
#                  instead of running them; the pretended thicken status is DRY_RUN_STATUS
#                  (default 75, "interrupted")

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

# ---- resubmission ---------------------------------------------------------------------------
# A job that thicken interrupted (status 75) is continued by a job with the same options:
#
#  1. `scontrol requeue $SLURM_JOB_ID` when the job may be requeued: SLURM_JOB_ID is set,
#     scontrol is on PATH, `scontrol show job` reports Requeue=1 (and BatchFlag=1), this shell
#     is the job's batch script (its parent process is slurmstepd, so a jobscript started by
#     hand inside an allocation never requeues that allocation) and REQUEUE is not "no". The
#     job keeps its id and every option it was submitted with (-p, -A, --time, --export, ...);
#     it starts again with its original environment, so the count of resubmissions is taken
#     from SLURM_RESTART_COUNT, which SLURM sets in requeued jobs. If the requeue is refused,
#     step 2 follows.
#  2. otherwise `sbatch` again, with the options of the running job recovered from
#     `scontrol -o show job $SLURM_JOB_ID`: --job-name, --partition, --account, --qos,
#     --time, --ntasks, --cpus-per-task, --mem or --mem-per-cpu (when non-zero), then
#     --export=ALL. The exported variables of the original --export (NAME, ARGS, TABLE, ...)
#     are in this job's environment and go along with --export=ALL, with RESUBMITS counted
#     up; other command-line options (--output, --mail-*, --constraint, --gres, --nodes,
#     --dependency, ...) are not recovered, and the #SBATCH lines of the script apply instead.
#  3. without SLURM_JOB_ID or scontrol (or when scontrol knows no such job): plain
#     `sbatch SBATCH_ARGS...`, which keeps only the #SBATCH lines and the environment.
#
# With DRY_RUN set, the scontrol query is made (it only reads) and the requeue or sbatch
# command that would follow is printed instead of run.
#
# Variables read here besides those above:
#   REQUEUE        "auto" (default): requeue when the job may be requeued; "no": never
#                  requeue, always submit a new job (step 2 or 3)
#   SLURM_JOB_ID, SLURM_RESTART_COUNT   set by SLURM

# job_field RECORD KEY
# Prints the value of KEY in RECORD, a one-line `scontrol -o show job` record of words
# KEY=VALUE. A value runs to the next word that starts a KEY=, so a JobName with spaces is
# read whole. Returns 1 when KEY is not in the record.
job_field() {
  local record=$1 key=$2 word value="" found=0
  local key_pattern='^[A-Za-z][A-Za-z0-9_:/]*='
  local -a words
  read -r -a words <<<"$record"
  for word in ${words[@]+"${words[@]}"}; do
    if [[ $word =~ $key_pattern ]]; then
      ((found)) && break
      if [[ $word == "$key="* ]]; then
        found=1
        value=${word#"$key="}
      fi
    elif ((found)); then
      value+=" $word"
    fi
  done
  ((found)) || return 1
  printf '%s\n' "$value"
}

# job_value_set VALUE: true when VALUE is a real setting, not one of scontrol's placeholders.
job_value_set() {
  case $1 in
    "" | "(null)" | "N/A" | "n/a" | "None" | "NONE" | "Partition_Limit") return 1 ;;
  esac
  return 0
}

# job_options RECORD
# Sets the array JOB_OPTIONS to the sbatch options that resubmit the job of RECORD with its
# job name, partition, account, QOS, time limit, task and CPU counts and memory (step 2).
job_options() {
  local record=$1 value
  JOB_OPTIONS=()
  value=$(job_field "$record" JobName) && job_value_set "$value" && JOB_OPTIONS+=("--job-name=$value")
  value=$(job_field "$record" Partition) && job_value_set "$value" && JOB_OPTIONS+=("--partition=$value")
  value=$(job_field "$record" Account) && job_value_set "$value" && JOB_OPTIONS+=("--account=$value")
  value=$(job_field "$record" QOS) && job_value_set "$value" && JOB_OPTIONS+=("--qos=$value")
  value=$(job_field "$record" TimeLimit) && job_value_set "$value" && JOB_OPTIONS+=("--time=$value")
  value=$(job_field "$record" NumTasks) && [[ $value =~ ^[0-9]+$ ]] && JOB_OPTIONS+=("--ntasks=$value")
  value=$(job_field "$record" CPUs/Task) && [[ $value =~ ^[0-9]+$ ]] && JOB_OPTIONS+=("--cpus-per-task=$value")
  if value=$(job_field "$record" MinMemoryNode) && [[ $value =~ ^[1-9][0-9.]*[KMGT]?$ ]]; then
    JOB_OPTIONS+=("--mem=$value")
  elif value=$(job_field "$record" MinMemoryCPU) && [[ $value =~ ^[1-9][0-9.]*[KMGT]?$ ]]; then
    JOB_OPTIONS+=("--mem-per-cpu=$value")
  fi
  JOB_OPTIONS+=(--export=ALL)
}

# job_may_requeue RECORD: true when the job of RECORD may requeue itself (step 1).
job_may_requeue() {
  local record=$1 value parent=""
  [[ ${REQUEUE:-auto} == no ]] && return 1
  value=$(job_field "$record" Requeue) && [[ $value == 1 ]] || return 1
  if value=$(job_field "$record" BatchFlag); then
    [[ $value == 0 ]] && return 1
  fi
  # Only the batch script itself (a child of slurmstepd) requeues its job.
  if [[ -r /proc/$PPID/comm ]]; then
    parent=$(<"/proc/$PPID/comm")
  else
    parent=$(ps -o comm= -p "$PPID" 2>/dev/null)
  fi
  [[ $parent == slurmstepd* ]]
}

# resubmit_if_interrupted STATUS SBATCH_ARGS...
# On status 75 continues the job as described above (requeue, or `sbatch [recovered
# options] SBATCH_ARGS...`, SBATCH_ARGS ending with the jobscript) and returns 0, or the
# status of a failed sbatch; otherwise returns STATUS. Exported variables go along.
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
  # A requeued job starts with its submission environment, without our RESUBMITS: SLURM
  # counts its requeues in SLURM_RESTART_COUNT.
  local count=${RESUBMITS:-0} restarts=${SLURM_RESTART_COUNT:-0}
  [[ $count =~ ^[0-9]+$ ]] || count=0
  [[ $restarts =~ ^[0-9]+$ ]] || restarts=0
  ((restarts > count)) && count=$restarts
  if ((count >= ${MAX_RESUBMITS:-50})); then
    echo "thicken-job: interrupted, but already resubmitted $count times (MAX_RESUBMITS); stopping" >&2
    return "$status"
  fi
  export RESUBMITS=$((count + 1))
  echo "thicken-job: interrupted with a checkpoint; resubmitting (resubmission $RESUBMITS)"

  local record=""
  if [[ -n ${SLURM_JOB_ID:-} ]]; then
    if command -v scontrol >/dev/null 2>&1; then
      record=$(scontrol -o show job "$SLURM_JOB_ID" 2>/dev/null | head -n 1) || record=""
      [[ $record == *JobId=* ]] || record=""
      [[ -n $record ]] || echo "thicken-job: scontrol knows no job $SLURM_JOB_ID; the options of its sbatch command line are not kept" >&2
    else
      echo "thicken-job: no scontrol: the options of job $SLURM_JOB_ID's sbatch command line are not kept" >&2
    fi
  fi

  if [[ -n $record ]] && job_may_requeue "$record"; then
    if [[ -n ${DRY_RUN:-} ]]; then
      echo "thicken-job: would requeue: scontrol requeue $SLURM_JOB_ID"
      return 0
    fi
    echo "thicken-job: requeueing job $SLURM_JOB_ID (same id, same options)"
    if scontrol requeue "$SLURM_JOB_ID"; then
      return 0
    fi
    echo "thicken-job: scontrol requeue $SLURM_JOB_ID failed; submitting a new job instead" >&2
  fi

  local -a JOB_OPTIONS=()
  [[ -n $record ]] && job_options "$record"
  if [[ -n ${DRY_RUN:-} ]]; then
    local shown
    shown=$(printf ' %q' ${JOB_OPTIONS[@]+"${JOB_OPTIONS[@]}"} "$@")
    echo "thicken-job: would submit: sbatch${shown}"
    return 0
  fi
  sbatch ${JOB_OPTIONS[@]+"${JOB_OPTIONS[@]}"} "$@"
}
