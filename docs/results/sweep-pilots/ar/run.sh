#!/bin/bash
# AR-head pilots on lift at 16.7 Hz: do FAST / VQ policies learn with a longer, faster schedule?
# usage: run.sh NAME REPR CODEC_SETS STEPS LR   (one thread; writes out/pilot/ar/NAME.*)
set -euo pipefail
cd /work/main
export OMP_WAIT_POLICY=passive
O=out/pilot/ar; D=$O/lift-16.7hz.hdf5
name=$1 repr=$2 sets=$3 steps=$4 lr=$5
log=$O/$name.log
codec=$O/$name.codec
setargs=(); for s in $sets; do setargs+=(--set "$s"); done
echo "[$(date -u +%T)] fit-codec $repr $sets" >>"$log"
[ -f "$codec" ] || build/trajcat fit-codec --codec "$repr" --data $D "${setargs[@]}" --seed 0 --threads 1 ${FIT_STEPS:+--steps $FIT_STEPS} --out "$codec" >>"$log" 2>&1
echo "[$(date -u +%T)] train-policy --steps $steps --lr $lr" >>"$log"
build/trajcat train-policy --data $D --repr "$repr" --codec "$codec" --preset small --steps "$steps" --batch 64 \
  --lr "$lr" --seed 0 --threads 1 --out $O/$name.ckpt --quiet >>"$log" 2>&1
echo "[$(date -u +%T)] eval" >>"$log"
build/trajcat eval --policy $O/$name.ckpt --task lift --fs 16.7 --episodes 50 --seed 10000 --json $O/$name.json --quiet >>"$log" 2>&1
build/trajcat eval --policy $O/$name.ckpt --task lift --fs 16.7 --episodes 50 --seed 10000 --constrained-decoding --json $O/$name-constrained.json --quiet >>"$log" 2>&1
echo "[$(date -u +%T)] done" >>"$log"
