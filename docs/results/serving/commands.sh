#!/usr/bin/env bash
# The runs behind docs/serving.md, "Measured" (2 cores, no GPU; OMP_WAIT_POLICY=passive; the
# trainings ran one thread each; every timed run below ran alone on the machine).
set -euo pipefail
export OMP_WAIT_POLICY=passive
mkdir -p out/serve
T=build/trajcat
# Demonstrations and policies (raw at 50 and 16.7 Hz, cat at 50 Hz on a lift tokenizer).
$T sim collect --task lift --fs 50 --episodes 50 --seed 0 --out out/serve/lift-50hz.hdf5
$T sim collect --task lift --fs 16.7 --episodes 50 --seed 0 --out out/serve/lift-16.7hz.hdf5
$T train-policy --data out/serve/lift-50hz.hdf5 --repr raw --preset small --steps 2500 --threads 1 \
  --out out/serve/lift-raw-50hz.ckpt                                                   # 254 s
$T train-policy --data out/serve/lift-16.7hz.hdf5 --repr raw --preset small --steps 2500 --threads 1 \
  --out out/serve/lift-raw-16.7hz.ckpt
$T train-tokenizer --data out/serve/lift-50hz.hdf5 out/serve/lift-16.7hz.hdf5 --fs-range 10:60 \
  --fs-range-per-batch --steps 4000 --batch 32 --threads 1 --out out/serve/lift-cat-tokenizer.ckpt  # 815 s
$T train-policy --data out/serve/lift-50hz.hdf5 --repr cat --tokenizer out/serve/lift-cat-tokenizer.ckpt \
  --preset small --steps 2500 --threads 1 --out out/serve/lift-cat-50hz.ckpt               # 60 s
D=docs/results/serving
# In process.
$T eval --policy out/serve/lift-raw-50hz.ckpt --task lift --fs 50 --episodes 50 --seed 10000 --threads 1 --json $D/lift-raw-50hz-in-process.json
$T eval --policy out/serve/lift-raw-16.7hz.ckpt --task lift --fs 16.7 --episodes 50 --seed 10000 --threads 1 --json $D/lift-raw-16.7hz-in-process.json
$T eval --policy out/serve/lift-cat-50hz.ckpt --task lift --fs 50 --episodes 50 --seed 10000 --threads 1 --json $D/lift-cat-50hz-in-process.json
# Load (the server in the bench's process), rows of 10 s.
for b in 1 8; do
  build/bench/trajcat_serve_load --policy out/serve/lift-raw-50hz.ckpt --sessions 1,4,16 --seconds 10 --fs 50 --max-batch $b --csv $D/load-raw-50hz-batch$b.csv
done
build/bench/trajcat_serve_load --policy out/serve/lift-raw-50hz.ckpt --sessions 1,4,16 --seconds 10 --fs 50 --max-batch 8 --workers 2 --csv $D/load-raw-50hz-batch8-workers2.csv
build/bench/trajcat_serve_load --policy out/serve/lift-cat-50hz.ckpt --sessions 1,4,16 --seconds 10 --fs 50 --max-batch 8 --csv $D/load-cat-50hz-batch8.csv
# Through the network, real time (one server per policy; traces gzipped afterwards).
remote() {  # policy fs name port
  $T serve --policy $1 --listen 127.0.0.1:$4 > $D/$3-serve.log 2>&1 &
  sleep 3
  $T eval --server 127.0.0.1:$4 --task lift --fs $2 --episodes 50 --seed 10000 --quiet \
    --json $D/$3-remote.json --trace $D/$3-remote-trace.csv --queue-plot docs/img/serve-queue-depth-$3.png | tee $D/$3-remote.log
  kill -INT %1; wait
}
remote out/serve/lift-raw-50hz.ckpt 50 lift-raw-50hz 50051
remote out/serve/lift-raw-16.7hz.ckpt 16.7 lift-raw-16.7hz 50052
remote out/serve/lift-cat-50hz.ckpt 50 lift-cat-50hz 50052
gzip -9n $D/*-trace.csv
# The Python client: 500 sequential Act calls, then its ActionQueue paced at 50 Hz for 60 s.
$T serve --policy out/serve/lift-raw-50hz.ckpt --listen 127.0.0.1:50051 > $D/python-latency-raw-50hz-serve.log 2>&1 &
sleep 3
PYTHONPATH=build/python /usr/bin/python3 bench/serve_python_latency.py --server 127.0.0.1:50051 --fs 50 \
  --requests 500 --queue-seconds 60 --json $D/python-latency-raw-50hz.json
kill -INT %1; wait
