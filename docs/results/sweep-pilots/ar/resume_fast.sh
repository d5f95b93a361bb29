#!/bin/bash
set -euo pipefail
cd /work/main; export OMP_WAIT_POLICY=passive
O=out/pilot/ar; D=$O/lift-16.7hz.hdf5; log=$O/fast-lr1e3.log
echo "[$(date -u +%T)] resume train-policy" >>$log
build/trajcat train-policy --data $D --repr fast --codec $O/fast-lr1e3.codec --preset small --steps 10000 --batch 64 --lr 1e-3 --seed 0 --threads 1 --out $O/fast-lr1e3.ckpt --quiet --resume >>$log 2>&1
echo "[$(date -u +%T)] eval" >>$log
build/trajcat eval --policy $O/fast-lr1e3.ckpt --task lift --fs 16.7 --episodes 50 --seed 10000 --json $O/fast-lr1e3.json --quiet >>$log 2>&1
build/trajcat eval --policy $O/fast-lr1e3.ckpt --task lift --fs 16.7 --episodes 50 --seed 10000 --constrained-decoding --json $O/fast-lr1e3-constrained.json --quiet >>$log 2>&1
echo "[$(date -u +%T)] done" >>$log
