#!/usr/bin/env bash
# Part 2 of scripts/demo.sh, on the recorded data in DATA (../shared/data): inspect every set,
# convert each to robomimic HDF5 and check the converted file reports the same statistics,
# resample G1 to 10 and 60 Hz, train a CAT tokenizer on G1 episodes 0-89 (default recipe) and
# measure it on held-out episodes 90-99 at five rates, round-trip a held-out episode (encode at
# 30 Hz, decode at 60 Hz) and benchmark the closed-form codecs on G1.
#   bash scripts/demo_recorded.sh DATA OUT STEPS
set -euo pipefail
cd "$(dirname "$0")/.."
DATA=$1
OUT=$2
STEPS=$3
T=./build/trajcat
step() { printf '\n== %s\n' "$*"; }

G1="$DATA/lerobot-g1-pick-bottle"
step "inspect the LeRobot G1 set"
$T inspect "$G1"
step "convert it to robomimic HDF5 and inspect the result"
$T convert "$G1" "$OUT/g1.hdf5"
$T inspect --json "$G1" > "$OUT/g1.inspect.json"
$T inspect --json "$OUT/g1.hdf5" > "$OUT/g1-converted.inspect.json"
# Same statistics apart from the path and format lines.
if ! diff <(grep -vE '"(path|format)"' "$OUT/g1.inspect.json") \
          <(grep -vE '"(path|format)"' "$OUT/g1-converted.inspect.json") >&2; then
  echo "converted statistics differ from the source (above)" >&2
  exit 1
fi
echo "converted file reports the same statistics as the source"
step "resample G1 to 10 Hz and 60 Hz"
$T resample "$G1" "$OUT/g1-10hz.hdf5" --fs 10
$T resample "$G1" "$OUT/g1-60hz.hdf5" --fs 60
$T inspect "$OUT/g1-10hz.hdf5" | head -8

step "PushT zarr (10 Hz, the store records no rate)"
$T inspect "$DATA/pusht-zarr/pusht_cchi_v7_replay.zarr" --fs 10 | head -12
$T convert "$DATA/pusht-zarr/pusht_cchi_v7_replay.zarr" "$OUT/pusht.hdf5" --fs 10

step "robosuite demos (20 Hz, OSC_POSE delta actions + gripper)"
for task in lift stack nut-assembly pick-place door wipe; do
  $T convert "$DATA/robosuite-demos/$task/demo.hdf5" "$OUT/robosuite-$task.hdf5" --fs 20
done
$T inspect "$OUT/robosuite-lift.hdf5" | head -10

step "train a CAT tokenizer on G1 (episodes 0-89, default recipe: rates 8-64 Hz; held out 90-99)"
$T train-tokenizer --data "$G1" --episodes 0-89 --val-episodes 90-99 --val-fs 10,30,60 \
  --steps "$STEPS" --warmup 50 --val-every 100 --out "$OUT/cat.ckpt"
$T info "$OUT/cat.ckpt"
step "held-out reconstruction at 10, 20, 30, 45 and 60 Hz"
$T eval-recon --ckpt "$OUT/cat.ckpt" --data "$G1" --episodes 90-99 --fs 10,20,30,45,60 \
  --stride 10 --json "$OUT/eval-recon.json"
step "encode held-out episode 95 at 30 Hz, decode the latents at 60 Hz"
$T encode --ckpt "$OUT/cat.ckpt" --data "$G1" --episodes 95 --out "$OUT/ep95.latents.json"
$T decode --ckpt "$OUT/cat.ckpt" --latents "$OUT/ep95.latents.json" --fs 60 \
  --out "$OUT/ep95-60hz.csv"
step "closed-form codecs on G1: size against reconstruction error (rate-distortion table and plot)"
$T bench-codecs --data "$G1" --name g1 --train-episodes 0-89 --test-episodes 90-99 --fs 10,30,60 \
  --codecs raw,dct,bspline,fast --sweep fast:scale=2,5,10,20 --quiet --out "$OUT/bench-codecs"
head -12 "$OUT/bench-codecs/results.md"
