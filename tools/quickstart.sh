#!/usr/bin/env bash
# Quick start: install what is missing, build in Release, run the coarse hopper in a vacuum
# for 0.3 s after the slit opens (a few minutes on 2 cores) and draw its pictures.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install_dependencies.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build
build/bin/grainflow run cases/hopper_vacuum_coarse.json --until 0.3
PYTHONPATH="$PWD/python" /usr/bin/python3 tools/plot_hopper.py output/hopper_vacuum_coarse  # the readers of python/grainflow
