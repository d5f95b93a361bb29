#!/bin/bash
# CAT (the balanced shared tokenizer, not refitted) against the DCT on the held-out sets, each
# at the rate it was recorded, in one error scale (bench-codecs: the 12 training files'
# quantile-normalized actions): is the rise of the error from 10 to 50 Hz the tokenizer's or the data's?
# Needs out/results/shared-balanced/{demos,cat.ckpt} (shared-balanced/run.sh) and
# out/results/heldout/ (the held-out sets of shared-tokenizer/heldout.log).
set -e
cd /work/main/out/results
export OMP_WAIT_POLICY=passive
D=shared-balanced/demos
for t in lift stack place; do for f in 10 16.7 20 25 40 50; do
  out=heldout-bench/$t-${f}hz
  [ -f $out/results.csv ] && continue
  cmd="bench-codecs --data $D/lift-10hz.hdf5 $D/lift-16.7hz.hdf5 $D/lift-25hz.hdf5 $D/lift-50hz.hdf5 $D/stack-10hz.hdf5 $D/stack-16.7hz.hdf5 $D/stack-25hz.hdf5 $D/stack-50hz.hdf5 $D/place-10hz.hdf5 $D/place-16.7hz.hdf5 $D/place-25hz.hdf5 $D/place-50hz.hdf5 --test-data heldout/$t-${f}hz.hdf5 --name $t --fs $f --codecs dct --codec-file shared-balanced/cat.ckpt --threads 1 --no-plot --quiet --out $out"
  echo "[$(date '+%F %T')] trajcat $cmd" >> heldout-bench/commands.log
  ../../build/trajcat $cmd > /dev/null
done; done
