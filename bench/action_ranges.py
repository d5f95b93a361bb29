"""Per-dimension spread of the recorded actions of one or more datasets: the 1 % and 99 %
quantiles (what the quantile normalizer maps to -1 and +1) and the standard deviation, one
CSV line per file and dimension. Shows how per-step delta actions shrink with the control
rate (the same motion at 5x the rate gives per-step values 5x smaller).

    /usr/bin/python3 bench/action_ranges.py DATA... [--dims N] [--json OUT]

Needs the Python module (build/python) and numpy (Debian python3-numpy)."""
import argparse, os, sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), '..', 'build', 'python'))
import trajcat  # noqa: E402
from json_report import write_json  # noqa: E402


def ranges(path, dims):
    actions = np.concatenate([e.actions for e in trajcat.load_dataset(path).episodes])
    actions = actions[:, :dims] if dims else actions
    q01, q99 = np.quantile(actions, [0.01, 0.99], axis=0)
    return [{'dim': d, 'q01': float(q01[d]), 'q99': float(q99[d]),
             'std': float(actions[:, d].std())} for d in range(actions.shape[1])]


def main():
    p = argparse.ArgumentParser()
    p.add_argument('data', nargs='+')
    p.add_argument('--dims', type=int, default=0, help='first N dimensions only (0 = all)')
    p.add_argument('--json')
    a = p.parse_args()
    report = {}
    print('data,dim,q01,q99,std')
    for path in a.data:
        report[path] = ranges(path, a.dims)
        for r in report[path]:
            print(f"{path},{r['dim']},{r['q01']:.4f},{r['q99']:.4f},{r['std']:.4f}")
    if a.json:
        write_json(a.json, {'ranges': report})


if __name__ == '__main__':
    main()
