#!/usr/bin/env bash
# Pretrain a CAT tokenizer on many tasks, fine-tune it on one, and measure what fine-tuning buys
# on held-out data of that task (docs/results.md, "Pretrain on many tasks, fine-tune on one"):
#   bash bench/finetune_demo.sh
#   PRETRAINED=out/results/robosuite-anchored/cat.ckpt STEPS=500 bash bench/finetune_demo.sh
# UNITS: the delta units of the tokenizers trained here (second, the default, or step: the
# docs/results.md runs of 2026-12 and before); fine-tuning keeps PRETRAINED's own.
# Tasks: the shared robosuite demos. Pretraining sees lift, stack, nut-assembly and pick-place
# (PRETRAINED: reuse a tokenizer trained so; else trained here for PRETRAIN_STEPS). The door demo
# (261 frames at 20 Hz, never seen in pretraining) is split in time: frames 0-173 to fine-tune
# on, frames 174-260 held out. Three tokenizers are compared on the held-out door frames, with
# the 4-coefficient DCT (the same 28 numbers per second) beside them, by one bench-codecs run:
#   pretrained    the many-task tokenizer as is (zero-shot on door)
#   finetuned     the same after STEPS steps on door frames 0-173 (--init, --lr FINETUNE_LR)
#   scratch       a tokenizer trained only on door frames 0-173 for the same STEPS
# Writes everything under OUT; the table is OUT/bench/results.md (CSV and JSON beside it).
set -euo pipefail
cd "$(dirname "$0")/.."
D=../shared/data/robosuite-demos
T=build/trajcat
OUT=${OUT:-out/results/finetune-door}
PRETRAINED=${PRETRAINED:-}
PRETRAIN_STEPS=${PRETRAIN_STEPS:-2000}
STEPS=${STEPS:-500}
FINETUNE_LR=${FINETUNE_LR:-3e-4}
THREADS=${THREADS:-1}
UNITS=${UNITS:-second}
export OMP_WAIT_POLICY=passive
mkdir -p "$OUT"

rm -f "$OUT/door-tune.hdf5" "$OUT/door-test.hdf5"
$T convert "$D/door/demo.hdf5" "$OUT/door-tune.hdf5" --fs 20 --frames 0:174
$T convert "$D/door/demo.hdf5" "$OUT/door-test.hdf5" --fs 20 --frames 174:

common=(--val-data "$OUT/door-test.hdf5" --val-fs 10,20,40 --threads "$THREADS")
if [ -z "$PRETRAINED" ]; then
  PRETRAINED=$OUT/pretrained.ckpt
  rm -f "$PRETRAINED"
  $T train-tokenizer --data "$D/lift/demo.hdf5" "$D/stack/demo.hdf5" \
    "$D/nut-assembly/demo.hdf5" "$D/pick-place/demo.hdf5" --fs 20 "${common[@]}" \
    --steps "$PRETRAIN_STEPS" --val-every "$PRETRAIN_STEPS" --delta-units "$UNITS" --out "$PRETRAINED"
fi
rm -f "$OUT/finetuned.ckpt" "$OUT/scratch.ckpt"
start=$(date +%s)
$T train-tokenizer --data "$OUT/door-tune.hdf5" --init "$PRETRAINED" --lr "$FINETUNE_LR" \
  "${common[@]}" --steps "$STEPS" --val-every "$STEPS" --out "$OUT/finetuned.ckpt"
middle=$(date +%s)
$T train-tokenizer --data "$OUT/door-tune.hdf5" "${common[@]}" --steps "$STEPS" \
  --val-every "$STEPS" --delta-units "$UNITS" --out "$OUT/scratch.ckpt"
end=$(date +%s)
echo "fine-tune: $((middle - start)) s, from scratch: $((end - middle)) s ($STEPS steps each)"

rm -rf "$OUT/bench"
$T bench-codecs --data "$OUT/door-tune.hdf5" --test-data "$OUT/door-test.hdf5" --name door \
  --fs 10,20,40 --codecs dct --sweep dct:coefficients=4 --codec-file "$PRETRAINED" \
  --codec-file "$OUT/finetuned.ckpt" --codec-file "$OUT/scratch.ckpt" --threads "$THREADS" \
  --no-plot --out "$OUT/bench"
cat "$OUT/bench/results.md"
