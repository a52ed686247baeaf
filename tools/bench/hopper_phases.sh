#!/usr/bin/env bash
# The paper's hopper at the phases of its 1.0 s run, as named states for grainflow-bench
# (issue 34, items 3 and 5), so that a change to the step is timed on the flow it will meet
# in minutes rather than in a 12-minute run.
#
#   tools/bench/hopper_phases.sh [air|vacuum] [CSV] [extra grainflow-bench arguments...]
#
# The states are made once and kept in $GRAINFLOW_BENCH_STATES/hopper_<medium>/ (default
# output/bench/states): the vacuum case's settled bed (cases/hopper_vacuum.json, the paper's
# settling, as the air case's description says), then cases/hopper_<medium>.json from it
# with the leapfrog at Courant 0.7 (the fast settings of docs/performance.md), stopping at
# each phase's time and keeping its final.chk as <phase>.chk:
#   opening    t = 0.05 s  the stream falls, nothing has reached the bin yet (at 0.16 s);
#   impact     t = 0.2 s   the stream falls onto the bin's floor and its pile;
#   emptying   t = 0.6 s   the hopper's last grains, the pile growing.
# Then each state is timed (grainflow-bench --from <phase>.chk, the same settings) on 1 and 2
# threads, one CSV row per phase and thread count appended to CSV (default
# output/bench/hopper_phases.csv; the row's `state` column names the phase's checkpoint).
# Delete the states folder after a change that alters the physics, so that they are made again.
#
# GRAINFLOW_PHASES_SMOKE=1 makes and times states of the coarse hopper (2.5 mm) at 1 and 2 ms
# from its unsettled bed,
# one step on one thread: the test hopper_phases_benchmark runs it so that the script cannot
# go stale unnoticed. GRAINFLOW_BIN names the folder of grainflow and grainflow-bench
# (default build/bin).
set -euo pipefail
cd "$(dirname "$0")/../.."
medium=${1:-air}
[[ $medium == air || $medium == vacuum ]] || { echo "hopper_phases.sh: expected air or vacuum, found '$medium'" >&2; exit 2; }
csv=${2:-output/bench/hopper_phases.csv}
shift $(($# < 2 ? $# : 2))
bin=${GRAINFLOW_BIN:-build/bin}
fast=(--set sph.integrator=leapfrog --set sph.courant_number=0.7)
case_file=cases/hopper_$medium.json
settle_case=cases/hopper_vacuum.json
phases=("opening 0.05" "impact 0.2" "emptying 0.6")
timing=(--steps 200 --repeats 5 --warmup 20)
states=${GRAINFLOW_BENCH_STATES:-output/bench/states}/hopper_$medium
if [[ ${GRAINFLOW_PHASES_SMOKE:-0} == 1 ]]; then
  [[ $medium == air ]] && case_file=cases/hopper_air_coarse.json || case_file=cases/hopper_vacuum_coarse.json
  phases=("opening 0.001" "impact 0.002")
  timing=(--steps 1 --repeats 1 --warmup 0 --threads 1)
fi
mkdir -p "$states" "$(dirname "$csv")"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

# The settled bed, once.
if [[ ! -f $states/settled.chk ]]; then
  if [[ ${GRAINFLOW_PHASES_SMOKE:-0} == 1 ]]; then
    # No settling in the smoke: the run's state at t = 0 stands for the settled bed.
    "$bin/grainflow" run "$case_file" --set run.settle.enabled=false --set run.end_time_s=0 --out "$scratch/settle" \
      --overwrite > /dev/null
    cp "$scratch/settle/final.chk" "$states/settled.chk"
  else
    echo "== settling $settle_case (the paper's settings)"
    "$bin/grainflow" run "$settle_case" --set run.end_time_s=0 --out "$scratch/settle" --overwrite > "$scratch/settle.log"
    cp "$scratch/settle/settled.chk" "$states/settled.chk"
  fi
fi

# Each phase from the one before.
from=$states/settled.chk
for phase in "${phases[@]}"; do
  read -r name time_s <<<"$phase"
  if [[ ! -f $states/$name.chk ]]; then
    echo "== running $case_file to t = $time_s s ($name)"
    "$bin/grainflow" run "$case_file" "${fast[@]}" --from "$from" --set run.end_time_s="$time_s" \
      --out "$scratch/$name" --overwrite > "$scratch/$name.log"
    cp "$scratch/$name/final.chk" "$states/$name.chk"
  fi
  from=$states/$name.chk
done

for phase in "${phases[@]}"; do
  read -r name _ <<<"$phase"
  echo "== $name"
  "$bin/grainflow-bench" "$case_file" "${fast[@]}" --from "$states/$name.chk" "${timing[@]}" --csv "$csv" "$@"
done
