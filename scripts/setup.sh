#!/usr/bin/env bash
# Idempotent set-up: installs the Debian 12 packages crowdrl needs when any is
# missing, selects the serial OpenBLAS (see docs/development.md, "BLAS"), then
# configures and builds with CMake + Ninja + ccache into build/.
# Usage: scripts/setup.sh            (build type RelWithDebInfo)
#        BUILD_DIR=out scripts/setup.sh
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config
  libtorch-dev libopenblas0-serial
  libdnnl-dev  # oneDNN headers: the learner's matrix products (docs/performance.md)
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libeigen3-dev libabsl-dev prometheus-cpp-dev libgtest-dev libgmock-dev
  libbenchmark-dev
  prometheus  # promtool and the server, for the monitoring tests
  openssl     # scripts/make_certs.sh, for the TLS tests
  zstd        # scripts/carry_run.sh (long runs across machines)
  clang libclang-rt-14-dev  # scripts/fuzz.sh (libFuzzer), the slow suite
)

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
    --no-install-recommends "${missing[@]}"
else
  echo "setup: all Debian packages present"
fi

# LibTorch links libblas.so.3; the pthread OpenBLAS breaks prometheus-cpp's
# civetweb threads (static TLS), so make sure the serial one is selected.
serial=/usr/lib/x86_64-linux-gnu/openblas-serial/libblas.so.3
if [ -e "$serial" ] && update-alternatives --query libblas.so.3-x86_64-linux-gnu >/dev/null 2>&1; then
  current=$(update-alternatives --query libblas.so.3-x86_64-linux-gnu | awk '/^Value:/ {print $2}')
  if [ "$current" != "$serial" ]; then
    echo "setup: selecting serial OpenBLAS for libblas.so.3"
    as_root update-alternatives --set libblas.so.3-x86_64-linux-gnu "$serial"
  fi
fi

BUILD_DIR=${BUILD_DIR:-build}
# CI builds with -Werror. Elsewhere the cached choice is kept: flipping a flag
# that every target sees would rebuild all LibTorch translation units.
extra=()
if [ "${CI:-}" = "true" ]; then extra+=(-DCROWDRL_WERROR=ON); fi
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCROWDRL_BUILD_TESTS=ON -DCROWDRL_BUILD_BENCH=ON "${extra[@]}" >/dev/null
echo "setup: building in $BUILD_DIR"
cmake --build "$BUILD_DIR"
