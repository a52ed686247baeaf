#!/usr/bin/env bash
# Fuzzes the case parser and the checkpoint reader with libFuzzer (clang, with AddressSanitizer
# and UndefinedBehaviorSanitizer), seeded from cases/ and from a checkpoint of a small run.
#   tools/fuzz.sh [SECONDS_PER_TARGET]   (default 300)
# Crashes, with the input that caused each, are left in build-fuzz/findings/<target>/.
# The seed checkpoint comes from the Release build (build/bin/grainflow: tools/test.sh).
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
for target in fuzz_case_parser fuzz_checkpoint; do
  corpus="$seeds/$([ $target = fuzz_case_parser ] && echo case || echo checkpoint)"
  mkdir -p "build-fuzz/findings/$target"
  echo "== $target, $seconds s"
  build-fuzz/bin/$target -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=4096 \
    -artifact_prefix="build-fuzz/findings/$target/" "$corpus" 2>&1 | grep -E "runtime error|ERROR|SUMMARY|Done|artifact" || true
done
echo "findings (crashing inputs):"; find build-fuzz/findings -type f | sed 's/^/  /'
