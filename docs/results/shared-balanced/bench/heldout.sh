#!/bin/bash
# The held-out sets of docs/results/shared-tokenizer/heldout.log (30 demonstrations, seed 50000).
set -e
cd /work/main
export OMP_WAIT_POLICY=passive
for t in lift stack place; do for f in 10 16.7 20 25 40 50; do
  [ -f out/results/heldout/$t-${f}hz.hdf5 ] && continue
  build/trajcat sim collect --task $t --fs $f --episodes 30 --seed 50000 --out out/results/heldout/$t-${f}hz.hdf5 > /dev/null 2>&1
done; done
