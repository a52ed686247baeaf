#!/usr/bin/env bash
# Builds grainflow with AddressSanitizer and UndefinedBehaviorSanitizer (gcc) in
# build-sanitize/ and runs the whole test suite there: any memory error, leak or undefined
# behaviour fails the test it happens in. About 3 times slower than the Release suite.
#   tools/sanitize.sh            # build and run every test
#   tools/sanitize.sh -R corpus  # build, then only the tests matching a ctest regex
set -euo pipefail
cd "$(dirname "$0")/.."
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
cmake -S . -B build-sanitize -G Ninja -DCMAKE_BUILD_TYPE=Sanitize -DCMAKE_CXX_FLAGS_SANITIZE="-O1 -g1" \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" -DCMAKE_SHARED_LINKER_FLAGS="$flags"
cmake --build build-sanitize
# halt_on_error: the first report fails the test; leaks are reported at exit.
export ASAN_OPTIONS=detect_leaks=1:halt_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir build-sanitize --output-on-failure -j "$(nproc)" "$@"
