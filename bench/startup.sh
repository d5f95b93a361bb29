#!/usr/bin/env bash
# Whole-process start-up and small-command times (issue 11, item 4), median of REPEATS runs:
#   bash bench/startup.sh            # REPEATS=11
# trajcat --version, trajcat-full --version, inspect of an HDF5 file and of the G1 set,
# convert of G1 to HDF5, and the JavaScript baseline: hyparquet (npm, installed on first use
# into bench/node/node_modules) decoding every column of the same G1 parquet files.
# Prints one line per case: median, min and max wall seconds, and the ratio to hyparquet.
set -euo pipefail
cd "$(dirname "$0")/.."
REPEATS=${REPEATS:-11}
BIN=${TRAJCAT_BUILD_DIR:-build}
G1=../shared/data/lerobot-g1-pick-bottle
LIFT=../shared/data/robosuite-demos/lift/demo.hdf5
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}

if [ ! -d bench/node/node_modules/hyparquet ]; then
  (cd bench/node && npm install --no-audit --no-fund --no-save hyparquet@1.33.0 >/dev/null)
fi

# median min max of REPEATS wall-clock runs of "$@" (stdout discarded; a failure stops the script)
time_runs() {
  local times=()
  for _ in $(seq "$REPEATS"); do
    rm -f "$OUT/g1.hdf5"
    local t0 t1
    t0=$(date +%s.%N)
    "$@" >/dev/null
    t1=$(date +%s.%N)
    times+=("$(awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.4f", b - a}')")
  done
  printf '%s\n' "${times[@]}" | sort -g | awk '{a[NR]=$1} END {printf "%.3f %.3f %.3f", a[int((NR+1)/2)], a[1], a[NR]}'
}

js=$(time_runs node bench/node/read_parquet_dir.mjs "$G1/data")
js_median=${js%% *}
printf "%-44s %8s %8s %8s %10s\n" case median_s min_s max_s vs_hyparquet
row() {
  local name=$1
  shift
  local r
  r=$(time_runs "$@")
  printf "%-44s %8s %8s %8s %9.1fx\n" "$name" $r "$(awk -v a="$js_median" -v b="${r%% *}" 'BEGIN {print a / b}')"
}
printf "%-44s %8s %8s %8s %10s\n" "hyparquet (node): decode G1 parquet" $js 1.0x
row "trajcat --version" "$BIN/trajcat" --version
row "trajcat-full --version (libtorch, MuJoCo)" "$BIN/trajcat-full" --version
row "trajcat inspect robosuite lift.hdf5" "$BIN/trajcat" inspect "$LIFT"
row "trajcat inspect G1 (parquet)" "$BIN/trajcat" inspect "$G1"
row "trajcat convert G1 -> HDF5" "$BIN/trajcat" convert "$G1" "$OUT/g1.hdf5"
