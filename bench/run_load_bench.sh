#!/usr/bin/env bash
# Prints the load-throughput table of docs/performance.md:  bash bench/run_load_bench.sh
set -euo pipefail
cd "$(dirname "$0")/.."
ninja -C build trajcat_load_bench >/dev/null
./build/bench/trajcat_load_bench --benchmark_format=console "$@"
