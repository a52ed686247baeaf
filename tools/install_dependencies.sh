#!/usr/bin/env bash
# Installs what grainflow needs on Debian 12 (run as root). Safe to run again.
set -euo pipefail
packages=(build-essential cmake ninja-build libeigen3-dev nlohmann-json3-dev libspdlog-dev libfmt-dev doctest-dev libcli11-dev libssl-dev
          libopenmpi-dev openmpi-bin libhypre-dev  # one case on many ranks (issue 35): mpicxx's libraries, mpirun, the air's distributed pressure solve
          python3 python3-numpy python3-matplotlib
          python3-venv python3-pip python3-setuptools python3-wheel  # pip install ./python, offline
          clang libclang-rt-dev llvm)  # tools/fuzz.sh (CI): libFuzzer, the sanitizers' runtimes, llvm-symbolizer
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"
fi
