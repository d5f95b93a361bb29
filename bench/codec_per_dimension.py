"""Per-dimension reconstruction error of fitted codec files on a dataset: which action
dimensions a codec loses (bench-codecs reports one NMSE over all of them).

    /usr/bin/python3 bench/codec_per_dimension.py DATA FS CODEC_FILE... [--window S] [--json OUT]

Every half-overlapping window of S seconds (N = round(FS * S) steps) of every episode is
encoded and decoded at FS; per dimension the MSE against the recorded actions, the recorded
actions' variance over those windows, and their ratio (NMSE) are printed as CSV. DATA must
be recorded at FS (resample it first otherwise). Needs the Python module (build/python) and
numpy (Debian python3-numpy)."""
import argparse, os, sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), '..', 'build', 'python'))
import trajcat  # noqa: E402
from json_report import write_json  # noqa: E402


def per_dimension(codec, dataset, fs, n):
    errors, recorded = [], []
    for episode in dataset.episodes:
        a = episode.actions
        for t in range(0, len(a) - n + 1, max(1, n // 2)):
            x = a[t:t + n]
            errors.append((codec.decode(codec.encode(x, fs), fs=fs, n=n) - x) ** 2)
            recorded.append(x)
    errors, recorded = np.concatenate(errors), np.concatenate(recorded)
    mse, var = errors.mean(0), recorded.var(0)
    return [{'dim': d, 'mse': float(mse[d]), 'variance': float(var[d]),
             'nmse': float(mse[d] / var[d]) if var[d] > 0 else None} for d in range(len(mse))]


def main():
    p = argparse.ArgumentParser()
    p.add_argument('data')
    p.add_argument('fs', type=float)
    p.add_argument('codecs', nargs='+')
    p.add_argument('--window', type=float, default=1.0)
    p.add_argument('--json')
    a = p.parse_args()
    dataset = trajcat.load_dataset(a.data, observations=False)
    n = max(1, round(a.fs * a.window))
    report = {'data': a.data, 'fs': a.fs, 'steps': n, 'codecs': {}}
    print('codec,dim,mse,variance,nmse')
    for path in a.codecs:
        rows = per_dimension(trajcat.codecs.load(path), dataset, a.fs, n)
        report['codecs'][path] = rows
        for r in rows:
            print(f"{path},{r['dim']},{r['mse']:.3e},{r['variance']:.3e},{r['nmse']}")
    if a.json:
        write_json(a.json, report)


if __name__ == '__main__':
    main()
