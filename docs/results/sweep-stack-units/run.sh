#!/usr/bin/env bash
# Stack with a tokenizer whose delta dimensions are per second (train-tokenizer --delta-units
# second), everything else as the stack sweep (docs/results/sweep-stack): the same 400
# demonstrations per rate, the same tokenizer recipe and budget, the same policy commands and
# evaluation scenes. Only the cat cells are rerun; raw does not use the tokenizer.
#
#   bash docs/results/sweep-stack-units/run.sh [RATES]     # default "25 50"; resumable
#
# Needs the sweep's demonstrations (made by its freq-sweep command, docs/results.md) in
# DEMOS (default out/results/sweep-stack/demos); writes under OUT (default out/units-stack).
set -euo pipefail
cd "$(dirname "$0")/../../.."
DEMOS=${DEMOS:-out/results/sweep-stack/demos}
OUT=${OUT:-out/units-stack}
RATES=${1:-25 50}
export OMP_WAIT_POLICY=passive
mkdir -p "$OUT/policies" "$OUT/eval" "$OUT/bench"

tok=(build/trajcat train-tokenizer --data "$DEMOS/stack-10hz.hdf5" "$DEMOS/stack-16.7hz.hdf5"
     "$DEMOS/stack-25hz.hdf5" "$DEMOS/stack-50hz.hdf5" --out "$OUT/cat.ckpt" --preset small
     --steps 10000 --batch 64 --lr 0.001 --seed 0 --delta-units second)
if [ ! -f "$OUT/cat.ckpt" ]; then "${tok[@]}"; else "${tok[@]}" --resume; fi

cell() {  # rate seed: the sweep's train-policy and eval commands for one cat cell
  local fs=$1 seed=$2 stem="stack-$1hz-cat-seed$2"
  [ -f "$OUT/eval/$stem.json" ] && return 0
  build/trajcat train-policy --data "$DEMOS/stack-${fs}hz.hdf5" --repr cat --tokenizer "$OUT/cat.ckpt" \
    --preset base --steps 10000 --batch 64 --lr 0.0003 --lr-min 3e-05 --seed "$seed" --threads 1 \
    --quiet --out "$OUT/policies/$stem.ckpt" $( [ -f "$OUT/policies/$stem.ckpt" ] && echo --resume )
  build/trajcat eval --policy "$OUT/policies/$stem.ckpt" --task stack --fs "$fs" --episodes 100 \
    --seed 10000 --threads 1 --json "$OUT/eval/$stem.json"
}
for fs in $RATES; do
  cell "$fs" 0 & cell "$fs" 1 & wait
  cell "$fs" 2
done

# The tokenizer's reconstruction of each rate's demonstrations, as sweep-stack/tokenizer-bench.
for r in 10 16.7 25 50; do
  build/trajcat bench-codecs --data "$DEMOS/stack-${r}hz.hdf5" --test-data "$DEMOS/stack-${r}hz.hdf5" \
    --name stack --fs "$r" --codecs dct --sweep dct:coefficients=4 --codec-file "$OUT/cat.ckpt" \
    --max-test-windows 3000 --timing-repeats 3 --threads 1 --no-plot --quiet --out "$OUT/bench/${r}hz"
done
for r in 10 50; do
  /usr/bin/python3 bench/codec_per_dimension.py "$DEMOS/stack-${r}hz.hdf5" "$r" "$OUT/cat.ckpt" \
    --json "$OUT/bench/cat-per-dimension-${r}hz.json"
done
/usr/bin/python3 bench/eval_reports_table.py "$OUT"/eval/*.json --json "$OUT/eval-table.json"
