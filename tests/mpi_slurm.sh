#!/usr/bin/env bash
# One case on two ranks under Slurm (issue 35, item 6): tools/slurm/mpi_run.sbatch submitted
# with --ntasks=2 runs the column's fall for 1 ms on two ranks and writes one folder whose
# summary says done, with the log's "on each of 2 ranks"; then a study with ranks_per_run 2
# submitted with --executor slurm runs its run likewise. Skipped (exit 77) where no Slurm
# controller answers: tools/slurm/one_node.sh brings one up on a Debian machine (CI does).
#   tests/mpi_slurm.sh GRAINFLOW SOURCE_DIR
set -euo pipefail
grainflow=$1
source_dir=$2
source "$(dirname "$0")/require_slurm.sh"
work=$(mktemp -d /tmp/grainflow-mpi-slurm-XXXXXX)
trap 'rm -rf "$work"' EXIT
job=$(cd "$work" && GRAINFLOW=$grainflow sbatch --parsable --export=ALL --ntasks=2 --cpus-per-task=1 \
  "$source_dir/tools/slurm/mpi_run.sbatch" "$source_dir/cases/column.json" --set run.settle.enabled=false \
  --set run.end_time_s=0.001 --set output.snapshot_interval_s=0 --out "$work/run")
for _ in $(seq 300); do
  [ -z "$(squeue -h -j "$job" 2>/dev/null)" ] && break
  sleep 1
done
cat "$work/grainflow-$job.out" | tail -3
grep -q "on each of 2 ranks" "$work/run/grainflow.log" || { echo "FAILED: the log does not show 2 ranks"; exit 1; }
status=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['status'])" "$work/run/summary.json")
[ "$status" = done ] || { echo "FAILED: status $status"; exit 1; }
echo "ok: job $job ran the column on 2 ranks"

# A study whose runs take 2 ranks each (ranks_per_run): its array task asks --ntasks=2 and
# starts the run under mpirun.
cat > "$work/study.json" <<JSON
{"case": "$source_dir/cases/column.json", "ranks_per_run": 2,
 "set": ["run.settle.enabled=false", "run.end_time_s=0.001", "output.snapshot_interval_s=0",
         "run.perturbation.velocity_m_per_s=0"],
 "metrics": [{"name": "steps", "summary_key": "steps"}]}
JSON
"$grainflow" study "$work/study.json" --out "$work/study" --executor slurm
study_job=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['runs']['seed1']['slurm_job'].split('_')[0])" "$work/study/study_runs.json")
for _ in $(seq 300); do
  [ -z "$(squeue -h -j "$study_job" 2>/dev/null)" ] && break
  sleep 1
done
grep -q "on each of 2 ranks" "$work/study/seed1/grainflow.log" || { echo "FAILED: the study's run does not show 2 ranks"; cat "$work/study/logs/seed1.log" | tail -5; exit 1; }
"$grainflow" study "$work/study.json" --out "$work/study" --report
grep -q "| 1 (1) | " "$work/study/study.md" || { echo "FAILED: the study's table lacks its run"; exit 1; }
echo "ok: job $study_job ran the study's run on 2 ranks"
