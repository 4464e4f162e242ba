#!/usr/bin/env bash
# The same log, seed and configuration give the same trajectory whatever the CPU: the scan
# matcher's vector lanes are compiled for the x86-64 baseline and for AVX2, and the loader picks
# one (core/slam/scan_matcher.cpp). This builds the baseline alone (ONBOARD_VECTOR_CLONES=OFF) in
# build-baseline/ and compares its outputs with build/'s (made by tools/test.sh) on a real log and
# on the main job. On a CPU without AVX2 both run the baseline and the check is trivially met.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ ! -x build/firmware/onboard ]; then
  echo "check_isa_determinism: build/firmware/onboard missing (run tools/test.sh first)" >&2
  exit 2
fi
if grep -qw avx2 /proc/cpuinfo; then
  echo "check_isa_determinism: this CPU has AVX2; build/ runs the AVX2 lanes, build-baseline/ the baseline"
else
  echo "check_isa_determinism: this CPU has no AVX2; both builds run the baseline lanes"
fi
cmake -S . -B build-baseline -DCMAKE_BUILD_TYPE=RelWithDebInfo -DONBOARD_TESTS=OFF -DONBOARD_VECTOR_CLONES=OFF > /dev/null
cmake --build build-baseline -j "$(nproc)" --target onboard

out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
log=../shared/data/intel/intel-raw-odometry.clf
status=0
for b in build build-baseline; do
  "$b/firmware/onboard" --hal replay --log "$log" --mode slam --particles 30 --seed 1 --no-progress \
    --out "$out/$b-intel" > /dev/null
  "$b/firmware/onboard" --hal sim --world office --mode explore --strategy ig_cl --particles 30 --no-progress \
    --out "$out/$b-office" > /dev/null
done
for run in intel office; do
  for f in trajectory.txt map.pgm; do
    if cmp -s "$out/build-$run/$f" "$out/build-baseline-$run/$f"; then
      echo "check_isa_determinism: $run $f identical"
    else
      echo "check_isa_determinism: $run $f DIFFERS between the AVX2 and the baseline lanes" >&2
      status=1
    fi
  done
done
exit $status
