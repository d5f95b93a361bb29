#!/bin/bash
# Recreate the balanced shared tokenizer (run.sh's collection and training commands) on a fresh
# machine, then the stack and place sweeps with it (raw evaluations and sweep.json copied from the
# unbalanced protocol sweeps sweep-<task>-shared). Run 2026-12-25; its log is recreate.log.
set -e
cd /work/main
T=build/trajcat
export OMP_WAIT_POLICY=passive
B=out/results/shared-balanced
mkdir -p $B/demos
L=/work/main/$B/recreate.log
log() { echo "[$(date '+%F %T')] $*" >> $L; }
collect() { # task episodes rates...
  local t=$1 n=$2; shift 2
  for f in "$@"; do
    [ -f $B/demos/$t-${f}hz.hdf5 ] && continue
    log trajcat sim collect --task $t --fs $f --episodes $n --seed 0 --out $B/demos/$t-${f}hz.hdf5
    $T sim collect --task $t --fs $f --episodes $n --seed 0 --out $B/demos/$t-${f}hz.hdf5 > /dev/null
  done
}
collect lift 100 10 16.7 25 50
collect stack 400 10 16.7 &
collect stack 400 25 50 &
wait
collect place 400 10 16.7 &
collect place 400 25 50 &
wait
cd $B
DATA=""
for t in lift stack place; do for f in 10 16.7 25 50; do DATA="$DATA demos/$t-${f}hz.hdf5"; done; done
CMD="train-tokenizer --data$DATA --out cat.ckpt --preset small --steps 10000 --batch 64 --lr 0.001 --seed 0 --delta-units second --balance files --threads 1"
if [ ! -f train.done ]; then
  log trajcat $CMD
  if [ -f cat.ckpt ]; then ../../../$T $CMD --resume > train.log 2>&1; else ../../../$T $CMD > train.log 2>&1; fi
  touch train.done
fi
log "sha256 $(sha256sum cat.ckpt)"
cd /work/main
for task in stack place; do
  S=out/results/sweep-$task-balanced
  mkdir -p $S/demos $S/eval
  for f in 10 16.7 25 50; do ln -f $B/demos/$task-${f}hz.hdf5 $S/demos/$task-${f}hz.hdf5; done
  [ -f $S/sweep.json ] || cp docs/results/sweep-$task-shared/sweep.json $S/
  cp -n docs/results/sweep-$task-shared/eval/*-raw-*.json $S/eval/
  log trajcat experiment freq-sweep --tasks $task ... --out $S
  $T experiment freq-sweep --tasks $task --fs 10,16.7,25,50 --methods cat,raw --demos 400 --episodes 100 --train-seeds 3 --policy-preset base --policy-steps 10000 --policy-batch 64 --cat-delta-units second --cat-tokenizer $B/cat.ckpt --jobs 2 --out $S > $S/run.log 2>&1
  log "done $task"
done
log all done
