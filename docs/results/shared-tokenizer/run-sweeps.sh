#!/bin/bash
# The three task sweeps with the one shared tokenizer (issue 12 item 1); raw/vq evaluations copied.
set -e
cd /work/main
while pgrep -f "train-tokenizer --data out/results/sweep-lift-shared" > /dev/null; do sleep 20; done
T=out/results/shared-tokenizer/cat.ckpt
export OMP_WAIT_POLICY=passive
build/trajcat experiment freq-sweep --tasks lift --fs 10,16.7,25,50 --methods cat,raw,vq --demos 100 --episodes 100 --train-seeds 3 --policy-preset small --policy-steps 3000 --policy-batch 64 --cat-delta-units second --cat-tokenizer $T --jobs 2 --out out/results/sweep-lift-shared
build/trajcat experiment freq-sweep --tasks stack --fs 10,16.7,25,50 --methods cat,raw --demos 400 --episodes 100 --train-seeds 3 --policy-preset base --policy-steps 10000 --policy-batch 64 --cat-delta-units second --cat-tokenizer $T --jobs 2 --out out/results/sweep-stack-shared
build/trajcat experiment freq-sweep --tasks place --fs 10,16.7,25,50 --methods cat,raw --demos 400 --episodes 100 --train-seeds 3 --policy-preset base --policy-steps 10000 --policy-batch 64 --cat-delta-units second --cat-tokenizer $T --jobs 2 --out out/results/sweep-place-shared
