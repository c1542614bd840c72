#!/usr/bin/env bash
# Set up a Debian 12 machine, build Dome and run `dome demo` (README's main command).
# Arguments go to `dome demo` (e.g. --output my-demo).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-debian.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"
build/cli/dome/dome demo "$@"
