"""Per-op profile of the reference CAT (../shared/bench/ref_cat.py) for comparison with
`trajcat_cat_speed --profile train|decode`: the same training step (3 profiled iterations after 3
warm-up steps) or 20 batch-1 decodes, top 25 ops by self CPU time, per iteration.
  OMP_WAIT_POLICY=passive /usr/bin/python3 bench/profile_reference.py --N 16 [--d 512 --L 8 --h 8] [--what decode]"""
import argparse, os, sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'shared', 'bench'))
sys.path.insert(0, os.environ.get('TRAJCAT_REF_DIR', ''))
import torch, torch.nn.functional as F
import ref_cat

p = argparse.ArgumentParser()
p.add_argument('--d', type=int, default=128); p.add_argument('--L', type=int, default=4)
p.add_argument('--h', type=int, default=4); p.add_argument('--N', type=int, default=16)
p.add_argument('--B', type=int, default=64); p.add_argument('--threads', type=int, default=2)
p.add_argument('--what', default='train')
a = p.parse_args(); torch.set_num_threads(a.threads); torch.manual_seed(0)
m = ref_cat.CAT(7, 4, a.d, a.h, a.L); opt = torch.optim.AdamW(m.parameters(), 1e-4)
x = torch.randn(a.B, a.N, 7); fs = torch.full((a.B,), 20.0)

def step():
    z = m.encode(x, fs); y = m.decode(z, a.N, fs)
    loss = F.mse_loss(y, x) + 0.1 * ref_cat.disperse(z)
    opt.zero_grad(); loss.backward(); opt.step()

for _ in range(3): step()
if a.what == 'train':
    reps = 3
    with torch.autograd.profiler.profile() as prof:
        for _ in range(reps): step()
else:
    reps = 20
    with torch.no_grad():
        z1 = m.encode(x[:1], fs[:1])
        for _ in range(5): m.decode(z1, a.N, fs[:1])
        with torch.autograd.profiler.profile() as prof:
            for _ in range(reps): m.decode(z1, a.N, fs[:1])
ev = prof.key_averages()
rows = sorted(ev, key=lambda e: -e.self_cpu_time_total)
total = sum(e.self_cpu_time_total for e in ev)
print(f"{'op (per iteration)':44s} {'calls':>8s} {'self ms':>12s} {'total ms':>12s} {'self%':>6s}")
for e in rows[:25]:
    print(f"{e.key[:44]:44s} {e.count / reps:8.1f} {e.self_cpu_time_total / 1e3 / reps:12.3f} "
          f"{e.cpu_time_total / 1e3 / reps:12.3f} {100 * e.self_cpu_time_total / total:5.1f}%")
print(f"{'all ops':44s} {sum(e.count for e in ev) / reps:8.1f} {total / 1e3 / reps:12.3f}")
