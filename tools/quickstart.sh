#!/usr/bin/env bash
# Quick start: install what is missing, build in Release, run the main case.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install_dependencies.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build
build/bin/grainflow run cases/column.json
