#!/bin/bash
# Pixel policies on stack at 16.7 Hz: raw and cat, 2 cameras (agentview, eye_in_hand) at 84 px,
# proprioception only; 10000 steps each, small preset, batch 64, one thread each, side by side.
set -e
cd "$(dirname "$0")/../../.."   # the repository root
mkdir -p out/vision-stack
export OMP_WAIT_POLICY=passive
T=./build/trajcat
D=out/vision-stack/stack200-84.hdf5
# 200 scripted-expert demonstrations (seeds 0..199) with both cameras at 84 px (9 min 34 s).
$T sim collect --task stack --fs 16.7 --episodes 200 --cameras agentview,eye_in_hand \
    --image-size 84 --out $D --overwrite
# cat: the lift sweep's tokenizer (docs/results.md, issue 12; trained on lift demonstrations only,
# so on stack it is a transfer): out/results/sweep-lift/cat.ckpt
for repr in raw cat; do
  extra=""
  [ "$repr" = cat ] && extra="--tokenizer out/results/sweep-lift/cat.ckpt"
  ( /usr/bin/time -v $T train-policy --data $D --repr $repr $extra --cameras agentview,eye_in_hand \
      --preset small --steps 10000 --batch 64 --threads 1 --seed 0 \
      --out out/vision-stack/stack-image-$repr.ckpt --overwrite --checkpoint-every 1000 \
      > out/vision-stack/train-$repr.log 2>&1 ) &
done
wait
for repr in raw cat; do
  /usr/bin/time -v $T eval --policy out/vision-stack/stack-image-$repr.ckpt --task stack --fs 16.7 \
      --episodes 100 --seed 10000 --threads 2 --json out/vision-stack/eval-$repr.json --overwrite \
      --render out/vision-stack/videos-$repr --render-episodes 2 > out/vision-stack/eval-$repr.log 2>&1
done
echo ALL_DONE > out/vision-stack/done
