#!/bin/bash
# Pixel policies on lift at 16.7 Hz: raw and cat, 2 cameras (agentview, eye_in_hand) at 84 px,
# proprioception only; 10000 steps each, small preset, batch 64, one thread each, side by side.
set -e
cd "$(dirname "$0")/../../.."   # the repository root
mkdir -p out/vision
export OMP_WAIT_POLICY=passive
T=./build/trajcat
D=out/vision/lift200-84.hdf5
# 200 scripted-expert demonstrations (seeds 0..199) with both cameras at 84 px (4 min 27 s).
$T sim collect --task lift --fs 16.7 --episodes 200 --cameras agentview,eye_in_hand \
    --image-size 84 --out $D --overwrite
# The CAT tokenizer of the lift sweep (docs/results.md, issue 12): out/results/sweep-lift/cat.ckpt
for repr in raw cat; do
  extra=""
  [ "$repr" = cat ] && extra="--tokenizer out/results/sweep-lift/cat.ckpt"
  ( /usr/bin/time -v $T train-policy --data $D --repr $repr $extra --cameras agentview,eye_in_hand \
      --preset small --steps 10000 --batch 64 --threads 1 --seed 0 \
      --out out/vision/lift-image-$repr.ckpt --overwrite --checkpoint-every 1000 \
      > out/vision/train-$repr.log 2>&1 ) &
done
wait
for repr in raw cat; do
  /usr/bin/time -v $T eval --policy out/vision/lift-image-$repr.ckpt --task lift --fs 16.7 \
      --episodes 100 --seed 10000 --threads 2 --json out/vision/eval-$repr.json --overwrite \
      --render out/vision/videos-$repr --render-episodes 2 > out/vision/eval-$repr.log 2>&1
done
echo ALL_DONE > out/vision/done
