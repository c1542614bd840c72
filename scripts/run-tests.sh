#!/usr/bin/env bash
# Set up a Debian 12 machine, build Dome and run its tests (README's test command).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-debian.sh
build=${DOME_BUILD_DIR:-build}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release ${DOME_CMAKE_ARGS:-} >/dev/null
cmake --build "$build" -j"$(nproc)"
ctest --test-dir "$build" -j"$(nproc)" --output-on-failure --timeout 600 ${DOME_CTEST_ARGS:-}
