#!/bin/bash
# Held-out reconstruction of the shared tokenizer and of the per-task sweep tokenizers on the
# same 30 held-out demonstrations per task (seeds 50000-50029) at each file's native rate.
set -e
cd /work/main/out/results/shared-tokenizer
T=/work/main/build/trajcat
run() {  # name ckpt task fs
  echo "[$(date '+%F %T')] trajcat eval-recon --ckpt $2 --data heldout/$3-$4hz.hdf5 --fs $4 --threads 1 --json recon/$1-$3-$4hz.json" >> commands.log
  $T eval-recon --ckpt $2 --data heldout/$3-$4hz.hdf5 --fs $4 --threads 1 --json recon/$1-$3-$4hz.json > /dev/null
}
for t in lift stack place; do for f in 10 16.7 20 25 40 50; do
  run shared cat.ckpt $t $f
done; done
for f in 10 16.7 20 25 40 50; do
  run own ../sweep-lift-units/cat.ckpt lift $f
  run own ../sweep-place/cat.ckpt place $f
done
