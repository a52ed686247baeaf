#!/usr/bin/env bash
# Builds grainflow with AddressSanitizer and UndefinedBehaviorSanitizer (gcc) in
# build-sanitize/ and runs the whole test suite there: any memory error, leak or undefined
# behaviour fails the test it happens in. Tests run 6 to 10 times slower than in the Release
# build (the coarse hopper in air: 606 s against 52-84 s), about an hour on 2 cores.
#   tools/sanitize.sh            # build and run every test
#   tools/sanitize.sh -R corpus  # build, then only the tests matching a ctest regex
set -euo pipefail
cd "$(dirname "$0")/.."
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
cmake -S . -B build-sanitize -G Ninja -DCMAKE_BUILD_TYPE=Sanitize -DCMAKE_CXX_FLAGS_SANITIZE="-O1 -g1" \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" -DCMAKE_SHARED_LINKER_FLAGS="$flags" \
  -DGRAINFLOW_TEST_TIMEOUT_S=14400
cmake --build build-sanitize
# halt_on_error: the first report fails the test; leaks are reported at exit.
export ASAN_OPTIONS=detect_leaks=1:halt_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir build-sanitize --output-on-failure -j "$(nproc)" "$@"
