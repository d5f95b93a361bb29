#!/usr/bin/env bash
# Data-parallel training speed on this machine: train-tokenizer with the same global batch as
# 1 process (1 and 2 threads) and as 2 ranks (--nproc 2, 1 thread each), in one invocation.
# Samples/s come from two runs per case (STEPS_A and STEPS_B steps): the difference of their
# wall-clock times removes start-up and data loading. Prints a table and writes CSV to $CSV.
#
#   bash bench/distributed_bench.sh                       # G1, tiny preset, batch 32
#   PRESET=small BATCH=64 bash bench/distributed_bench.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${TRAJCAT:-build/trajcat}
DATA=${DATA:-../shared/data/lerobot-g1-pick-bottle}
PRESET=${PRESET:-tiny}
BATCH=${BATCH:-32}
STEPS_A=${STEPS_A:-20}
STEPS_B=${STEPS_B:-80}
CSV=${CSV:-docs/results/distributed_bench.csv}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}

# wall seconds of one training run: case name, steps, extra flags
run() {
  local name=$1 steps=$2
  shift 2
  local t0 t1
  t0=$(date +%s.%N)
  "$BIN" train-tokenizer --data "$DATA" --episodes 0-89 --preset "$PRESET" --batch "$BATCH" \
    --steps "$steps" --warmup 0 --val-every 100000 --checkpoint-every 100000 --quiet \
    --out "$WORK/$name-$steps.ckpt" "$@" >/dev/null
  t1=$(date +%s.%N)
  echo "$t1 - $t0" | bc -l
}

echo "case,ranks,threads_per_rank,preset,global_batch,samples_per_s" >"$CSV"
printf '%-22s %6s %8s %14s\n' case ranks threads samples/s
for spec in "1proc-1thread 1 1" "1proc-2threads 1 2" "2ranks-1thread 2 1"; do
  set -- $spec
  name=$1 ranks=$2 threads=$3
  flags=(--threads "$threads")
  if [ "$ranks" -gt 1 ]; then flags+=(--nproc "$ranks"); fi
  ta=$(run "$name" "$STEPS_A" "${flags[@]}")
  tb=$(run "$name" "$STEPS_B" "${flags[@]}")
  rate=$(echo "($STEPS_B - $STEPS_A) * $BATCH / ($tb - $ta)" | bc -l)
  printf '%-22s %6d %8d %14.1f\n' "$name" "$ranks" "$threads" "$rate"
  printf '%s,%d,%d,%s,%d,%.1f\n' "$name" "$ranks" "$threads" "$PRESET" "$BATCH" "$rate" >>"$CSV"
done
echo "wrote $CSV"
