#!/bin/bash
# Pixel policies on one task at 16.7 Hz: raw and cat, 2 cameras (agentview, eye_in_hand) at 84 px,
# proprioception only; 10000 steps each, small preset, batch 64, one thread each, side by side.
#   bash bench/vision_policies.sh TASK OUT_DIR
# Collects 200 scripted-expert demonstrations (seeds 0..199) with both cameras, trains both
# policies (cat through the lift sweep's tokenizer, out/results/sweep-lift/cat.ckpt, docs/results.md
# issue 12), evaluates each on 100 unseen scenes (seeds 10000+). docs/results/vision-*/run.sh call it.
set -e
TASK=$1
OUT=$2
[ -n "$TASK" ] && [ -n "$OUT" ] || { echo "usage: $0 TASK OUT_DIR" >&2; exit 2; }
cd "$(dirname "$0")/.."   # the repository root
mkdir -p "$OUT"
export OMP_WAIT_POLICY=passive
T=./build/trajcat
D=$OUT/${TASK}200-84.hdf5
$T sim collect --task "$TASK" --fs 16.7 --episodes 200 --cameras agentview,eye_in_hand \
    --image-size 84 --out "$D" --overwrite
for repr in raw cat; do
  extra=""
  [ "$repr" = cat ] && extra="--tokenizer out/results/sweep-lift/cat.ckpt"
  ( /usr/bin/time -v $T train-policy --data "$D" --repr $repr $extra --cameras agentview,eye_in_hand \
      --preset small --steps 10000 --batch 64 --threads 1 --seed 0 \
      --out "$OUT/$TASK-image-$repr.ckpt" --overwrite --checkpoint-every 1000 \
      > "$OUT/train-$repr.log" 2>&1 ) &
done
wait
for repr in raw cat; do
  /usr/bin/time -v $T eval --policy "$OUT/$TASK-image-$repr.ckpt" --task "$TASK" --fs 16.7 \
      --episodes 100 --seed 10000 --threads 2 --json "$OUT/eval-$repr.json" --overwrite \
      --render "$OUT/videos-$repr" --render-episodes 2 > "$OUT/eval-$repr.log" 2>&1
done
echo ALL_DONE > "$OUT/done"
