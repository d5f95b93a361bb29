"""Batch-1 encode latency of the reference CAT (../shared/bench/ref_cat.py), timed exactly as
ref_cat.py times its batch-1 decode (same seed, model, threads; 50 calls under no_grad). ref_cat.py
itself only reports decode; this adds the encoder for bench/compare_reference.sh. Prints
`encode_b1_ms=...`."""
import argparse, os, sys, time
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'shared', 'bench'))
sys.path.insert(0, os.environ.get('TRAJCAT_REF_DIR', ''))
import torch
import ref_cat

p = argparse.ArgumentParser()
p.add_argument('--d', type=int, default=128); p.add_argument('--L', type=int, default=4)
p.add_argument('--h', type=int, default=4); p.add_argument('--K', type=int, default=4)
p.add_argument('--A', type=int, default=7); p.add_argument('--N', type=int, default=16)
p.add_argument('--threads', type=int, default=2)
a = p.parse_args(); torch.set_num_threads(a.threads); torch.manual_seed(0)
m = ref_cat.CAT(a.A, a.K, a.d, a.h, a.L)
x = torch.randn(1, a.N, a.A); fs = torch.full((1,), 20.0)
with torch.no_grad():
    for _ in range(5): m.encode(x, fs)
    t1 = time.perf_counter()
    for _ in range(50): m.encode(x, fs)
    lat = (time.perf_counter() - t1) / 50
print(f"encode_b1_ms={lat*1e3:.2f}")
