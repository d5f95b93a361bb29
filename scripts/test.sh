#!/usr/bin/env bash
# Build (through setup.sh: fast when already set up) and run the default test suite: every
# test labelled "unit". Long runs carry the label "long": run them with `ctest --test-dir build -L long`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD_DIR=${TRAJCAT_BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" -L unit -j "$(nproc)" --output-on-failure -V ${TRAJCAT_CTEST_ARGS:-}
