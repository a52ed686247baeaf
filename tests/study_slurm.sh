#!/usr/bin/env bash
# grainflow study --executor slurm against a real Slurm (docs/studies.md): a small study
# submitted as array jobs (the stage first, the runs depending on it), its table once they
# are done, and a run stopped by SIGTERM (what a time limit sends first) continued by the
# study submitted again. Skipped (exit 77) where no Slurm controller answers:
# tools/slurm/one_node.sh brings one up on a Debian machine.
#   tests/study_slurm.sh GRAINFLOW SOURCE_DIR
set -euo pipefail
grainflow=$1
source_dir=$2
source "$(dirname "$0")/require_slurm.sh"
work=$(mktemp -d /tmp/grainflow-slurm-XXXXXX)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAILED: $*"; exit 1; }

# Waits until Slurm holds none of the jobs named in the study's record.
wait_for_jobs() {
  for _ in $(seq 300); do
    jobs=$(/usr/bin/python3 -c "import json,sys; r=json.load(open(sys.argv[1]))['runs']; print(','.join(sorted({v['slurm_job'].split('_')[0] for v in r.values() if 'slurm_job' in v})))" "$1/study_runs.json")
    [ -z "$(squeue -h -j "$jobs" 2>/dev/null)" ] && return 0
    sleep 1
  done
  fail "the jobs $jobs did not end in 300 s"
}

study() {  # FILE END_TIME_S STAGE: a study of the 2-D column collapse (almansi, two seeds)
  cat > "$1" <<JSON
{"case": "$source_dir/cases/validation/column_collapse_2d.json",
 "set": ["run.end_time_s=$2", "output.snapshot_interval_s=0", "run.settle.max_time_s=0.005"],
 "stage": {"enabled": $3},
 "axes": [{"name": "law", "values": [{"name": "almansi", "set": ["constitutive.model=almansi"]}]}],
 "replicates": 2,
 "metrics": [{"name": "front", "summary_key": "deposit.front_m", "unit": "m"}]}
JSON
}

# 1. A stage and two runs as two array jobs; the table once they are done.
study "$work/small.json" 0.01 true
"$grainflow" study "$work/small.json" --executor slurm --out "$work/small" | tee "$work/submit.log"
grep -q "1 stage(s) (job [0-9]*) and 2 run(s) (job [0-9]*) submitted" "$work/submit.log" || fail "no submission line"
wait_for_jobs "$work/small"
"$grainflow" study "$work/small.json" --report --out "$work/small"
grep -q "^law-almansi_seed1,almansi,1,done,0," "$work/small/study.csv" || fail "seed 1 not done: $(cat "$work/small/study.csv")"
grep -q "^law-almansi_seed2,almansi,2,done,0," "$work/small/study.csv" || fail "seed 2 not done"
grep -q "stage/settled.chk" "$work/small/law-almansi_seed1/run.json" || fail "the run did not branch from the stage"

# 2. SIGTERM to a running task (as its time limit sends first): the run stops with its
#    interrupted.chk; the study submitted again continues it to done.
study "$work/long.json" 0.6 false
"$grainflow" study "$work/long.json" --executor slurm --out "$work/long" --jobs 1
job=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['runs']['law-almansi_seed1']['slurm_job'])" "$work/long/study_runs.json")
for _ in $(seq 60); do
  [ -f "$work/long/law-almansi_seed1/run.json" ] && [ "$(squeue -h -j "$job" -o %T)" = "RUNNING" ] && break
  sleep 0.5
done
sleep 2
scancel --full --signal=TERM "$job"
wait_for_jobs "$work/long"
[ -f "$work/long/law-almansi_seed1/interrupted.chk" ] || fail "SIGTERM left no interrupted.chk"
grep -q '"status": "interrupted"' "$work/long/slurm/records/law-almansi_seed1.json" || fail "the task's record does not say interrupted"
"$grainflow" study "$work/long.json" --executor slurm --out "$work/long"
wait_for_jobs "$work/long"
"$grainflow" study "$work/long.json" --report --out "$work/long"
grep -q "^law-almansi_seed1,almansi,1,done,0," "$work/long/study.csv" || fail "the continued run is not done: $(cat "$work/long/study.csv")"
grep -q "interrupted.chk" "$work/long/law-almansi_seed1/run.json" || fail "the run was not continued from its interrupted.chk"
echo "passed: submitted, waited, tabulated; SIGTERM, interrupted.chk, continued"
