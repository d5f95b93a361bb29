#!/usr/bin/env bash
# trajcat's CAT tokenizer against the plain-PyTorch reference (../shared/bench/ref_cat.py) on the
# same libtorch, side by side in one invocation:
#
#   bash bench/compare_reference.sh [--rounds R] [--baseline BUILD_DIR] [--out DIR]
#                                   [--steps-small S] [--steps-paper P] [--quick]
#
# Configs (action dim 7, K = 4, batch 64, 2 threads): small N = 16, small N = 50, paper preset
# (d 512, 8 + 8 layers, 8 heads) N = 16. For each round and config it runs trajcat
# (build/bench/trajcat_cat_speed), optionally an older build of it (--baseline: a build dir with
# bench/trajcat_cat_speed, for before/after tables) and the reference (ref_cat.py for training
# and decode, bench/ref_encode_latency.py for encode), one right after the other, and reports
# the median over rounds of each figure and of the per-round ratios (adjacent runs see about
# the same load on shared cores). The fp32 GEMM peak is measured in each round by
# trajcat_cat_speed --gemm (best of 256..1024), of libtorch's at::mm (the reference's products)
# and of trajcat's nn::linear (oneDNN; the table's % of peak); trajcat's GFLOP/s counts the
# model's matrix products analytically (training = 3 × forward). Every process runs with
# OMP_WAIT_POLICY=passive under `nice`. Writes compare_reference.{csv,json} into --out
# (default docs/results/perf/) and prints a Markdown table.
set -euo pipefail
cd "$(dirname "$0")/.."

ROUNDS=2
BASELINE=""
OUT=docs/results/perf
QUICK=0
STEPS_SMALL=20
STEPS_PAPER=5
while [ $# -gt 0 ]; do
  case "$1" in
    --rounds) ROUNDS=$2; shift 2 ;;
    --baseline) BASELINE=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --quick) QUICK=1; shift ;;
    --steps-small) STEPS_SMALL=$2; shift 2 ;;
    --steps-paper) STEPS_PAPER=$2; shift 2 ;;
    *) echo "compare_reference.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done

REF_DIR=${TRAJCAT_REF_DIR:-../shared/bench}
PY=${TRAJCAT_REF_PYTHON:-/usr/bin/python3}
[ -f "$REF_DIR/ref_cat.py" ] || { echo "compare_reference.sh: no $REF_DIR/ref_cat.py" >&2; exit 1; }
"$PY" -c 'import torch' 2>/dev/null || {
  echo "compare_reference.sh: $PY has no torch (apt-get install python3-torch)" >&2; exit 1; }
ninja -C build trajcat_cat_speed >/dev/null
if [ -n "$BASELINE" ] && [ ! -x "$BASELINE/bench/trajcat_cat_speed" ]; then
  echo "compare_reference.sh: no $BASELINE/bench/trajcat_cat_speed" >&2; exit 1
fi

export OMP_WAIT_POLICY=passive
export TRAJCAT_REF_DIR="$REF_DIR"
RUN="nice -n 5"
mkdir -p "$OUT"
RAW=$(mktemp)
trap 'rm -f "$RAW"' EXIT

# name | trajcat args | reference args | steps
CONFIGS=(
  "small-N16|--preset small --N 16|--N 16|$STEPS_SMALL"
  "small-N50|--preset small --N 50|--N 50|$STEPS_SMALL"
  "paper-N16|--preset paper --N 16|--N 16 --d 512 --L 8 --h 8|$STEPS_PAPER"
)
if [ "$QUICK" = 1 ]; then
  CONFIGS=("small-N16|--preset small --N 16|--N 16|5")
fi

{
  echo "# machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
  echo "# load before: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "# libtorch (python): $("$PY" -c 'import torch; print(torch.__version__)')"
} >&2

for round in $(seq 1 "$ROUNDS"); do
  first=1
  for cfg in "${CONFIGS[@]}"; do
    IFS='|' read -r name targs rargs steps <<<"$cfg"
    gemm=""
    [ "$first" = 1 ] && gemm="--gemm"
    first=0
    echo "round $round: $name" >&2
    j=$($RUN ./build/bench/trajcat_cat_speed $targs --steps "$steps" --threads 2 $gemm)
    echo "trajcat|$round|$name|$j" >>"$RAW"
    if [ -n "$BASELINE" ]; then
      j=$($RUN "$BASELINE/bench/trajcat_cat_speed" $targs --steps "$steps" --threads 2)
      echo "baseline|$round|$name|$j" >>"$RAW"
    fi
    r=$($RUN "$PY" "$REF_DIR/ref_cat.py" $rargs --steps "$steps" --threads 2)
    e=$($RUN "$PY" bench/ref_encode_latency.py $rargs --threads 2)
    echo "reference|$round|$name|$r $e" >>"$RAW"
  done
done
echo "# load after: $(cut -d' ' -f1-3 /proc/loadavg)" >&2

"$PY" bench/compare_reference_table.py "$RAW" "$OUT"
