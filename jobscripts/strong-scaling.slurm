#!/bin/bash
# Strong scaling of one state over 1, 2, 4, ..., P ranks in one job: `thicken bench
# -bench_scaling strong` times the same packing on the first k ranks for each k and prints one
# BENCH line per k (time per step, stage split, KSP iterations, efficiency T1 / (k Tk)).
# This script collects them into <NAME>.tsv (columns by the BENCH fields' names, with the memory
# per particle, the slowest rank's compute, the busiest rank's traffic and the separator tree's
# largest front and Gflop per factorisation on its costliest path). Weak scaling: MODE=weak
# (N per rank fixed), or jobscripts/weak-scaling.slurm.
#
#   sbatch --ntasks=16 --export=ALL,NAME=strong-4e4,ARGS="-N 40000 -phi 0.76 -stress_unit F0/a_s -stress 50 -mu_r 0.3" strong-scaling.slurm
#   DRY_RUN=1 bash strong-scaling.slurm     # prints the command instead of running it
#
#SBATCH --job-name=thicken-scaling
#SBATCH --ntasks=16
#SBATCH --cpus-per-task=1
#SBATCH --exclusive
#SBATCH --time=02:00:00
#SBATCH --output=%x-%j.out

set -u

# ---- site settings: edit or pass with --export ------------------------------------------
THICKEN_HOME=${THICKEN_HOME:-$HOME/thicken}
THICKEN=${THICKEN:-$THICKEN_HOME/build/thicken}
RANKS=${RANKS:-${SLURM_NTASKS:-16}}
LAUNCH=${LAUNCH:-srun -n $RANKS}           # or "mpiexec -n $RANKS"
# ---- the benchmark ------------------------------------------------------------------------
NAME=${NAME:-strong-scaling}
MODE=${MODE:-strong}
ARGS=${ARGS:--N 40000 -phi 0.76 -stress_unit F0/a_s -stress 50 -mu_r 0.3}
STEPS=${STEPS:-36}   # several cycles of the adaptive lag (docs/performance.md)
WARMUP=${WARMUP:-0.0005}

cd "${SLURM_SUBMIT_DIR:-.}" || exit 1
# ARGS and LAUNCH are split into words on purpose.
# shellcheck disable=SC2086
cmd=($LAUNCH "$THICKEN" bench $ARGS -bench_steps "$STEPS" -bench_warmup_strain "$WARMUP" -bench_scaling "$MODE" -log_view)
if [ -n "${DRY_RUN:-}" ]; then
  echo "${cmd[*]} > $NAME.log"
  echo "grep ^BENCH $NAME.log -> $NAME.tsv"
  exit 0
fi
"${cmd[@]}" > "$NAME.log" 2>&1
status=$?
# The BENCH lines' fields by name (key=value), one row per rank count; efficiency is 1 on one rank.
columns="ranks N ms_per_step cpu_ms_per_step Solve_ms Assembly_ms Comm_ms ksp_its kB_per_particle compute_max_ms messages kB_sent separator largest_front separator_gflop efficiency"
grep '^BENCH' "$NAME.log" | awk -v columns="$columns" '
  BEGIN { n = split(columns, c, " "); for (k = 1; k <= n; ++k) printf "%s%s", c[k], (k < n ? "\t" : "\n") }
  { delete v; v["efficiency"] = 1
    for (f = 2; f <= NF; ++f) { split($f, kv, "="); v[kv[1]] = kv[2] }
    for (k = 1; k <= n; ++k) printf "%s%s", (c[k] in v ? v[c[k]] : "-"), (k < n ? "\t" : "\n") }' > "$NAME.tsv"
echo "thicken bench ($MODE scaling, up to $RANKS ranks): status $status, table $NAME.tsv"
cat "$NAME.tsv"
exit $status
