#!/usr/bin/env bash
# trajcat's main job. Part 1 needs nothing beside the project: the MuJoCo suite records its own
# scripted-expert demonstrations (lift, stack, push, peg-insert at 20 Hz; drawer held out), a
# CAT tokenizer is trained on them with the default recipe (rates drawn from 8-64 Hz) and
# measured on the task it never saw at 10, 20 and 40 Hz, a held-out drawer episode is encoded
# at 20 Hz and decoded at 50 Hz, the closed-form codecs are benchmarked on the same split, and a
# small frequency experiment trains cat and raw policies and evaluates them in closed loop.
# Part 2 runs on the recorded data beside the project (../shared/data, or TRAJCAT_SHARED_DATA)
# when it is there: inspect and convert every set, resample G1, train and evaluate a tokenizer
# on G1 and benchmark the codecs on it. Outputs go to out/demo/. DEMO_STEPS sets the
# tokenizers' training steps, DEMO_CAT_STEPS / DEMO_POLICY_STEPS the experiment's budget.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
T=./build/trajcat
DATA=${TRAJCAT_SHARED_DATA:-../shared/data}
OUT=out/demo
mkdir -p "$OUT"
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
STEPS=${DEMO_STEPS:-300}
step() { printf '\n== %s\n' "$*"; }

step "the simulated tasks"
$T sim tasks
step "record scripted-expert demonstrations at 20 Hz (lift, stack, push, peg-insert; drawer held out)"
SIM=()
for task in lift stack push peg-insert drawer; do
  $T sim collect --task "$task" --fs 20 --episodes 8 --out "$OUT/sim-$task.hdf5"
  [ "$task" = drawer ] || SIM+=("$OUT/sim-$task.hdf5")
done
$T inspect "$OUT/sim-lift.hdf5" | head -10
step "resample the drawer demonstrations to 10 Hz and 40 Hz"
$T resample "$OUT/sim-drawer.hdf5" "$OUT/sim-drawer-10hz.hdf5" --fs 10
$T resample "$OUT/sim-drawer.hdf5" "$OUT/sim-drawer-40hz.hdf5" --fs 40

step "train a CAT tokenizer on the four tasks (default recipe: rates 8-64 Hz), validated on drawer"
$T train-tokenizer --data "${SIM[@]}" --val-data "$OUT/sim-drawer.hdf5" --val-fs 10,20,40 \
  --steps "$STEPS" --warmup 50 --val-every 100 --out "$OUT/sim-cat.ckpt"
$T info "$OUT/sim-cat.ckpt"
step "reconstruction of the unseen drawer task at 10, 20, 40 and 50 Hz"
$T eval-recon --ckpt "$OUT/sim-cat.ckpt" --data "$OUT/sim-drawer.hdf5" --fs 10,20,40,50 \
  --json "$OUT/sim-eval-recon.json"
step "encode drawer episode 0 at 20 Hz, decode the latents at 50 Hz"
$T encode --ckpt "$OUT/sim-cat.ckpt" --data "$OUT/sim-drawer.hdf5" --episodes 0 \
  --out "$OUT/sim-drawer-ep0.latents.json"
$T decode --ckpt "$OUT/sim-cat.ckpt" --latents "$OUT/sim-drawer-ep0.latents.json" --fs 50 \
  --out "$OUT/sim-drawer-ep0-50hz.csv"
step "codecs on the simulated demonstrations: size against reconstruction error on drawer"
$T bench-codecs --data "${SIM[@]}" --test-data "$OUT/sim-drawer.hdf5" --name sim --fs 10,20,40 \
  --codecs raw,dct,bspline,fast --codec-file "$OUT/sim-cat.ckpt" --quiet --out "$OUT/sim-bench-codecs"
head -14 "$OUT/sim-bench-codecs/results.md"

step "frequency experiment, small budget: lift at 10 and 25 Hz, cat vs raw policies in closed loop"
# One output directory per budget and delta units: a sweep refuses to reuse cells made with
# other settings (directories from before per-second units became the default were per step).
SWEEP="$OUT/freq-sweep-cat${DEMO_CAT_STEPS:-300}-policy${DEMO_POLICY_STEPS:-600}-second"
$T experiment freq-sweep --tasks lift --fs 10,25 --demos 20 --episodes 10 \
  --cat-steps "${DEMO_CAT_STEPS:-300}" --policy-steps "${DEMO_POLICY_STEPS:-600}" --jobs 2 \
  --out "$SWEEP"
cat "$SWEEP/table.md"

if [ ! -d "$DATA" ]; then
  printf '\nno recorded data at %s (set TRAJCAT_SHARED_DATA): skipped the steps on real data\n' "$DATA"
  printf 'demo finished: outputs in %s\n' "$OUT"
  exit 0
fi
bash scripts/demo_recorded.sh "$DATA" "$OUT" "$STEPS"
printf '\ndemo finished: outputs in %s\n' "$OUT"
