#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job: the simulated robot explores the office
# world on its own (SLAM with 30 particles, IG_CL viewpoint selection) until it is mapped.
# Outputs in the folder given (default out/office).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-out/office}"
tools/bootstrap.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo > /dev/null
cmake --build build -j "$(nproc)" --target onboard
./build/firmware/onboard --hal sim --world office --mode explore --strategy ig_cl --particles 30 --out "$out"
