#!/usr/bin/env bash
# Cost per particle per step from 9000 to 1,008,000 particles (issue 5): the column of
# cases/column.json widened in x and deepened in y (periodic front and rear) at the same
# 1.667 mm spacing and 50 layers, so that every size has the same pressure profile.
#
#   tools/bench/scaling.sh [CSV] [extra grainflow-bench arguments...]
#
# Appends one row per size and thread count to CSV (default output/bench/scaling.csv).
set -euo pipefail
cd "$(dirname "$0")/../.."
csv=${1:-output/bench/scaling.csv}
shift || true
mkdir -p "$(dirname "$csv")"
spacing=1.6666667e-3
for size in "60 3" "120 12" "240 24" "240 84"; do
  read -r nx ny <<<"$size"
  x_m=$(awk "BEGIN { print $nx * $spacing }")
  y_m=$(awk "BEGIN { print $ny * $spacing }")
  particles=$((nx * ny * 50))
  # Fewer steps for the larger sizes: each repeat should take a few seconds.
  steps=$((200 * 9000 / particles)); steps=$((steps < 10 ? 10 : steps))
  build/bin/grainflow-bench cases/column.json --set "bed.counts=[$nx,$ny,50]" \
    --set "geometry.domain.max_m=[$x_m,$y_m,0.12]" --steps "$steps" --repeats 5 --warmup 5 --csv "$csv" "$@"
done
