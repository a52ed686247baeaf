#!/usr/bin/env bash
# Cost per particle per step from 9000 to 1,008,000 particles (issue 5): the column of
# cases/column.json widened in x and deepened in y (periodic front and rear) at the same
# 1.667 mm spacing and 50 layers, so that every size has the same pressure profile.
#
#   tools/bench/scaling.sh [CSV] [extra grainflow-bench arguments...]
#
# Appends one row per size and thread count to CSV (default output/bench/scaling.csv).
# GRAINFLOW_SCALING_SMOKE=1 times only the smallest size, one step on one thread: the test
# scaling_benchmark runs it so that the benchmark cannot go stale unnoticed. GRAINFLOW_BIN
# names the folder of grainflow-bench (default build/bin).
set -euo pipefail
cd "$(dirname "$0")/../.."
csv=${1:-output/bench/scaling.csv}
shift || true
mkdir -p "$(dirname "$csv")"
spacing=1.6666667e-3
sizes=("60 3" "120 12" "240 24" "240 84")
timing=(--repeats 5 --warmup 5)
if [[ ${GRAINFLOW_SCALING_SMOKE:-0} == 1 ]]; then sizes=("60 3"); timing=(--repeats 1 --warmup 0 --threads 1); fi
for size in "${sizes[@]}"; do
  read -r nx ny <<<"$size"
  x_m=$(awk "BEGIN { print $nx * $spacing }")
  y_m=$(awk "BEGIN { print $ny * $spacing }")
  particles=$((nx * ny * 50))
  # Fewer steps for the larger sizes: each repeat should take a few seconds.
  steps=$((200 * 9000 / particles)); steps=$((steps < 10 ? 10 : steps))
  [[ ${GRAINFLOW_SCALING_SMOKE:-0} == 1 ]] && steps=1
  "${GRAINFLOW_BIN:-build/bin}/grainflow-bench" cases/column.json --set "bed.counts=[$nx,$ny,50]" \
    --set "geometry.domain.max_m=[$x_m,$y_m,0.12]" --steps "$steps" "${timing[@]}" --csv "$csv" "$@"
done
