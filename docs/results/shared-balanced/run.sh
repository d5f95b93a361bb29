#!/bin/bash
# The protocol's shared tokenizer with --balance files (every one of the 12 files an equal
# share), otherwise the command of docs/results/shared-tokenizer/commands.log, and its held-out
# reconstruction on the same 30 held-out demonstrations per task and rate (seeds 50000-50029).
set -e
cd /work/main/out/results/shared-balanced
T=/work/main/build/trajcat
export OMP_WAIT_POLICY=passive
log() { echo "[$(date '+%F %T')] $*" >> commands.log; }
mkdir -p demos heldout recon
for t in stack place; do for f in 10 16.7 25 50; do
  [ -f demos/$t-${f}hz.hdf5 ] && continue
  log trajcat sim collect --task $t --fs $f --episodes 400 --seed 0 --out demos/$t-${f}hz.hdf5
  $T sim collect --task $t --fs $f --episodes 400 --seed 0 --out demos/$t-${f}hz.hdf5 > /dev/null
done; done
for f in 10 16.7 25 50; do ln -f ../sweep-lift-units/demos/lift-${f}hz.hdf5 demos/lift-${f}hz.hdf5; done
for t in lift stack place; do for f in 10 16.7 20 25 40 50; do
  [ -f heldout/$t-${f}hz.hdf5 ] && continue
  log trajcat sim collect --task $t --fs $f --episodes 30 --seed 50000 --out heldout/$t-${f}hz.hdf5
  $T sim collect --task $t --fs $f --episodes 30 --seed 50000 --out heldout/$t-${f}hz.hdf5 > /dev/null
done; done
# A core of its own: the lift sweep's FAST cells run two at a time until seeds 0 and 1 are
# evaluated, then seed 2 alone.
E=../sweep-lift-units/eval
while [ ! -f $E/lift-50hz-fast-seed0.json ] || [ ! -f $E/lift-50hz-fast-seed1.json ]; do sleep 30; done
DATA=""
for t in lift stack place; do for f in 10 16.7 25 50; do DATA="$DATA demos/$t-${f}hz.hdf5"; done; done
CMD="train-tokenizer --data$DATA --out cat.ckpt --preset small --steps 10000 --batch 64 --lr 0.001 --seed 0 --delta-units second --balance files --threads 1"
log trajcat $CMD
if [ -f cat.ckpt ]; then $T $CMD --resume > train.log 2>&1 || true; else $T $CMD > train.log 2>&1; fi
for t in lift stack place; do for f in 10 16.7 20 25 40 50; do
  log trajcat eval-recon --ckpt cat.ckpt --data heldout/$t-${f}hz.hdf5 --fs $f --threads 1 --json recon/balanced-$t-${f}hz.json
  $T eval-recon --ckpt cat.ckpt --data heldout/$t-${f}hz.hdf5 --fs $f --threads 1 --json recon/balanced-$t-${f}hz.json > /dev/null
done; done
log done
