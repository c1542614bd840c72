#!/usr/bin/env bash
# Install everything Dome's build, tests and demo need on Debian 12.
# Non-interactive; does nothing (no apt-get at all) when every package is present.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libembree-dev libopenimageio-dev openimageio-tools libopenexr-dev
  libceres-dev libbenchmark-dev libgtest-dev libgmock-dev libcli11-dev nlohmann-json3-dev
  libgphoto2-dev libassimp-dev libturbojpeg0-dev
  libegl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri
  # the fuzz build (tests/fuzz/run.sh): clang with libFuzzer, its sanitizer runtimes and OpenMP
  clang-14 libclang-rt-14-dev libfuzzer-14-dev libomp-14-dev
  glmark2-data blender-data
  python3 python3-numpy python3-matplotlib
)
# Benchmarks compare with peers; install them with DOME_SETUP_BENCH=1.
if [[ "${DOME_SETUP_BENCH:-0}" == 1 ]]; then
  packages+=(blender python3-skimage hyperfine)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  exit 0
fi
echo "setup: installing ${missing[*]}" >&2
sudo=""
if [[ $(id -u) -ne 0 ]]; then sudo=sudo; fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
