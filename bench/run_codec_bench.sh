#!/usr/bin/env bash
# Prints the CAT speed table of docs/performance.md:  bash bench/run_codec_bench.sh
# OMP_WAIT_POLICY=passive keeps OpenMP from spin-waiting when other work shares the cores.
set -euo pipefail
cd "$(dirname "$0")/.."
ninja -C build trajcat_codec_bench >/dev/null
OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive} ./build/bench/trajcat_codec_bench --benchmark_format=console "$@"
