#!/usr/bin/env bash
# Fuzzes the case parser and the checkpoint reader with libFuzzer (clang, with AddressSanitizer
# and UndefinedBehaviorSanitizer), seeded from cases/, the bad inputs, a checkpoint of a small
# run and the saved corpus tests/fuzz/corpus/<target>/ (read only: what the fuzzer finds goes
# to build-fuzz/seeds/). CI runs it for 60 s per target (.ci/run).
#   tools/fuzz.sh [SECONDS_PER_TARGET]   (default 300)
# Crashes, with the input that caused each, are left in build-fuzz/findings/<target>/, and the
# script then exits with 1. The seed checkpoint comes from the Release build
# (build/bin/grainflow: tools/test.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-300}"
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DGRAINFLOW_FUZZ=ON -DGRAINFLOW_NATIVE_ARCH=OFF -DBUILD_TESTING=OFF
cmake --build build-fuzz --target fuzz_case_parser fuzz_checkpoint
seeds=build-fuzz/seeds
rm -rf "$seeds" && mkdir -p "$seeds/case" "$seeds/checkpoint"
find cases tests/bad_inputs -name '*.json' -exec cp {} "$seeds/case/" \;
cat > "$seeds/small.json" <<'JSON'
{"geometry": {"domain": {"min_m": [0, 0, 0], "max_m": [0.01, 0.005, 0.01]},
              "faces": {"y_min": "periodic", "y_max": "periodic"}},
 "bed": {"min_m": [0, 0, 0], "counts": [2, 1, 2], "spacing_m": 0.0025},
 "run": {"end_time_s": 1e-5, "settle": {"enabled": false}}, "output": {"directory": "build-fuzz/seed_run"}}
JSON
build/bin/grainflow run "$seeds/small.json" --overwrite > /dev/null
cp build-fuzz/seed_run/final.chk "$seeds/checkpoint/"
rm -rf build-fuzz/findings
failed=()
for target in fuzz_case_parser fuzz_checkpoint; do
  corpus="$seeds/$([ $target = fuzz_case_parser ] && echo case || echo checkpoint)"
  mkdir -p "build-fuzz/findings/$target"
  echo "== $target, $seconds s"
  # libFuzzer exits non-zero on a crash, a sanitizer report, a timeout or a start that failed;
  # the next target still runs.
  build-fuzz/bin/$target -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=4096 \
    -print_final_stats=1 -artifact_prefix="build-fuzz/findings/$target/" "$corpus" "tests/fuzz/corpus/$target" \
    > "build-fuzz/$target.log" 2>&1 || failed+=("$target")
  grep -E "runtime error|ERROR|SUMMARY|Done|artifact|stat::number_of_executed_units|stat::new_units_added" \
    "build-fuzz/$target.log" || true
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "failed: ${failed[*]} (logs: build-fuzz/<target>.log); crashing inputs:"
  find build-fuzz/findings -type f | sed 's/^/  /'
  exit 1
fi
echo "no findings"
