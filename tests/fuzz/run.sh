#!/usr/bin/env bash
# tests/fuzz/run.sh [SECONDS]: configure and build the fuzz targets in
# build-fuzz/ (clang-14, libFuzzer + ASan + UBSan) and run each for SECONDS
# (default 30) on a scratch copy of its seed corpus, so that the inputs a
# run finds do not grow the repository. Any crash, hang (10 s per input),
# sanitizer report, leak or memory blow-up (2 GB) fails the script; the
# input that caused it is kept in build-fuzz/fuzz-artifacts/.
# DOME_FUZZ_TARGETS="ply off" runs only those; DOME_FUZZ_JOBS sets the build's -j.
set -euo pipefail
seconds=${1:-30}
cd "$(dirname "$0")/../.."
targets=(${DOME_FUZZ_TARGETS:-ply off rig_json btf_header scene ubo2014 manifest})

# -O1 with line tables only: stack traces name lines, and the build stays
# short on CI's 2 cores. Only the libraries the targets link are compiled.
build_start=$(date +%s)
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_CXX_FLAGS_DEBUG="-O1 -gline-tables-only" -DCMAKE_C_FLAGS_DEBUG="-O1 -gline-tables-only" \
  -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14 \
  -DDOME_FUZZ=ON -DDOME_BUILD_TESTS=OFF -DDOME_BUILD_BENCHMARKS=OFF "-DDOME_STAGES=acquire;render;btf" >/dev/null
cmake --build build-fuzz -j"${DOME_FUZZ_JOBS:-$(nproc)}" --target fuzz
echo "fuzz build: $(( $(date +%s) - build_start )) s"

export ASAN_OPTIONS=detect_leaks=1:suppressions=$PWD/.ci/lsan.supp
export LSAN_OPTIONS=suppressions=$PWD/.ci/lsan.supp
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export OMP_NUM_THREADS=1  # one input at a time; threads only add noise to the coverage
artifacts=$PWD/build-fuzz/fuzz-artifacts
mkdir -p "$artifacts"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
failed=()
for target in "${targets[@]}"; do
  cp -r "tests/fuzz/corpus/fuzz_$target" "$scratch/fuzz_$target"
  log=$scratch/fuzz_$target.log
  options=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -artifact_prefix="$artifacts/fuzz_$target-"
           -print_final_stats=1)
  # The JSON readers' keys, so that mutations reach past the unknown-key checks.
  if [[ -f tests/fuzz/fuzz_$target.dict ]]; then options+=(-dict="tests/fuzz/fuzz_$target.dict"); fi
  start=$(date +%s)
  if build-fuzz/tests/fuzz/fuzz_"$target" "$scratch/fuzz_$target" "${options[@]}" >"$log" 2>&1; then
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
    echo "fuzz_$target: ok, ${runs:-?} inputs in $(( $(date +%s) - start )) s"
  else
    echo "fuzz_$target: FAILED (input kept in $artifacts/):"
    tail -n 60 "$log"
    failed+=("$target")
  fi
done
if ((${#failed[@]})); then
  echo "fuzz: findings in ${failed[*]}" >&2
  exit 1
fi
