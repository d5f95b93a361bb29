#!/usr/bin/env bash
# Install every system dependency trajcat uses (Debian 12, apt-get) and build Release into build/.
# Idempotent: packages already present are not reinstalled and the build is incremental.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git
  libtorch-dev libopenblas0-openmp libgloo-dev libdnnl-dev
  # Debian's oneDNN is built with its OpenCL GPU runtime: its CMake config needs the OpenCL headers
  ocl-icd-opencl-dev
  libmujoco-dev libqhull-dev libosmesa6-dev ffmpeg
  libavformat-dev libavcodec-dev libswscale-dev libavutil-dev
  libhdf5-dev libsnappy-dev libzstd-dev zlib1g-dev libblosc-dev liblz4-dev libssl-dev
  nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev libpng-dev
  gnuplot-nox
  # serving (trajcat serve, eval --server): gRPC + protobuf, and the Python client's runtime
  libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc
  python3-grpcio python3-protobuf openssl
  # the Python module (python/, import trajcat) and its tests
  pybind11-dev python3-dev python3-numpy python3-pytest
  # bench/compare_reference.sh: the PyTorch reference on the same libtorch 1.13; perf profiles
  python3-torch linux-perf
)
# Only for the libFuzzer build of bench/fuzz.sh (TRAJCAT_FUZZ_PACKAGES=1 bash scripts/setup.sh);
# the normal build does not use clang.
if [ "${TRAJCAT_FUZZ_PACKAGES:-0}" = 1 ]; then
  PACKAGES+=(clang-14 libclang-rt-14-dev)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# ccache: paths below the checkout are hashed relative to it, so another clone (CI) reuses the
# cache; sloppiness lets it cache the translation units that use precompiled headers.
export CCACHE_BASEDIR="$PWD"
export CCACHE_SLOPPINESS=${CCACHE_SLOPPINESS:-pch_defines,time_macros,include_file_mtime,include_file_ctime}

BUILD_TYPE=${TRAJCAT_BUILD_TYPE:-Release}
BUILD_DIR=${TRAJCAT_BUILD_DIR:-build}
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE="$BUILD_TYPE" ${TRAJCAT_CMAKE_ARGS:-}
fi
cmake --build "$BUILD_DIR" -j "$(nproc)"
