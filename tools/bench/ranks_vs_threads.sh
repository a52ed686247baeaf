#!/usr/bin/env bash
# The cost of MPI on one node (issue 35, item 5): the same run on 1 rank x 1 thread, 1 rank x
# 2 threads and 2 ranks x 1 thread, alternating, each `rounds` times, and the median wall time
# of its run proper (summary.json's run_wall_time_s). The case: cases/column.json's 9000
# particles falling from their lattice, settling off, for `end_time` simulated seconds (the
# default 0.004 s: 2045 steps of the midpoint rule). Run it alone: on 2 cores a second process
# ruins every figure.
#
#   tools/bench/ranks_vs_threads.sh [rounds] [end_time_s] [CSV] [CASE run's options...]
#
# With CASE (and its options, such as --from a state of tools/bench/hopper_phases.sh and the
# fast settings) that case runs to end_time_s instead, settling as the case says: the hopper
# in air at its impact is
#   tools/bench/ranks_vs_threads.sh 3 0.202 CSV cases/hopper_air.json \
#     --from output/bench/states/hopper_air/impact.chk --set sph.integrator=leapfrog --set sph.courant_number=0.7
#
# GRAINFLOW_RANKS_HYPRE=1 adds 2 ranks x 1 thread with the air's pressure equation divided
# among the ranks (--set air.parameters.pressure_solver=hypre; a case in air only), the case
# column then naming it "[hypre]".
#
# Appends one row per configuration (date, git revision, ranks, threads, median seconds,
# seconds per step) to CSV (default output/bench/ranks_vs_threads.csv). GRAINFLOW_BIN names the
# folder of grainflow (default build/bin); GRAINFLOW_RANKS_SMOKE=1 runs one short round (the
# test ranks_vs_threads_benchmark, so that the benchmark cannot go stale unnoticed).
set -euo pipefail
cd "$(dirname "$0")/../.."
rounds=${1:-3}
end_time=${2:-0.004}
csv=${3:-output/bench/ranks_vs_threads.csv}
case_file=${4:-cases/column.json}
if (($# > 4)); then run_options=("${@:5}"); elif (($# == 4)); then run_options=(); else
  run_options=(--set run.settle.enabled=false)
fi
if [[ ${GRAINFLOW_RANKS_SMOKE:-0} == 1 ]]; then rounds=1; end_time=0.0001; fi
bin=${GRAINFLOW_BIN:-build/bin}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1  # CI runs as root
mkdir -p "$(dirname "$csv")"
# A run from a checkpoint counts its steps from the checkpoint's.
start_steps=0
for ((k = 0; k + 1 < ${#run_options[@]}; k++)); do
  if [[ ${run_options[k]} == --from ]]; then
    start_steps=$(PYTHONPATH=python /usr/bin/python3 -c \
      "import grainflow, sys; print(grainflow.read_checkpoint(sys.argv[1], verify=False).header['steps'])" "${run_options[k + 1]}")
  fi
done
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
configurations=("1 1" "1 2" "2 1")
if [[ ${GRAINFLOW_RANKS_HYPRE:-0} == 1 ]]; then configurations+=("2 1 hypre"); fi
declare -A times
for ((round = 0; round < rounds; round++)); do
  for configuration in "${configurations[@]}"; do
    read -r ranks threads solver <<<"$configuration"
    out="$scratch/r${ranks}t${threads}${solver}_$round"
    solver_options=()
    if [[ -n $solver ]]; then solver_options=(--set air.parameters.pressure_solver="$solver"); fi
    OMP_NUM_THREADS=$threads mpiexec -np "$ranks" --bind-to none "$bin/grainflow" run "$case_file" \
      "${run_options[@]}" "${solver_options[@]}" --set run.end_time_s="$end_time" --set output.snapshot_interval_s=0 \
      --out "$out" >"$out.log" 2>&1
    times[$configuration]+="$(/usr/bin/python3 -c "import json; s = json.load(open('$out/summary.json')); print(s['run_wall_time_s'], s['steps'] - $start_steps)") "
  done
done
[[ -f $csv ]] || echo "date,revision,case,ranks,threads,rounds,median_run_wall_s,ms_per_step" >"$csv"
revision=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
for configuration in "${configurations[@]}"; do
  read -r ranks threads solver <<<"$configuration"
  label=$case_file
  if [[ -n $solver ]]; then label="$case_file [$solver]"; fi
  /usr/bin/python3 - "$ranks" "$threads" "$rounds" "$revision" "$csv" "$label" ${times[$configuration]} <<'EOF'
import datetime, statistics, sys
ranks, threads, rounds, revision, csv, case = sys.argv[1:7]
pairs = sys.argv[7:]
walls = [float(w) for w in pairs[0::2]]
steps = int(pairs[1])
median = statistics.median(walls)
print(f"{ranks} rank(s) x {threads} thread(s){case[len(case.split(' ')[0]):]}: median {median:.2f} s over {rounds} rounds "
      f"({1e3 * median / steps:.3f} ms a step; each: {', '.join(f'{w:.2f}' for w in walls)})")
with open(csv, "a") as f:
    f.write(f"{datetime.date.today()},{revision},{case},{ranks},{threads},{rounds},{median:.4f},{1e3 * median / steps:.4f}\n")
EOF
done
