"""Per-dimension error of a VQ codec file decoded from the first l residual levels of each code
(l = 1 .. quantizers): how much each level adds, and where the error stops falling.

    /usr/bin/python3 bench/vq_level_prefix.py DATA FS VQ_CODEC... [--window S] [--every K] [--json OUT]

Windows of S seconds (N = round(FS * S) steps), half-overlapping, of every K-th episode are
encoded at FS; each code (shape {quantizers, tokens}, level 0 first) is decoded from its first
l rows (the codec reads a short stream as the coarser code) and compared with the recorded
actions. NMSE per dimension = MSE / variance of the recorded actions over those windows. DATA
must be recorded at FS. Needs the Python module (build/python) and numpy."""
import argparse, os, sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), '..', 'build', 'python'))
import trajcat  # noqa: E402
from json_report import write_json  # noqa: E402


def level_errors(codec, dataset, fs, n, every):
    errors, recorded = {}, []
    for episode in dataset.episodes[::every]:
        a = episode.actions
        for t in range(0, len(a) - n + 1, max(1, n // 2)):
            x = a[t:t + n]
            code = codec.encode(x, fs)
            recorded.append(x)
            for levels in range(1, code.shape[0] + 1):
                prefix = np.ascontiguousarray(code[:levels])
                errors.setdefault(levels, []).append((codec.decode(prefix, fs=fs, n=n) - x) ** 2)
    var = np.concatenate(recorded).var(0)
    return [{'levels': levels, 'nmse': (np.concatenate(e).mean(0) / var).tolist()}
            for levels, e in sorted(errors.items())]


def main():
    p = argparse.ArgumentParser()
    p.add_argument('data')
    p.add_argument('fs', type=float)
    p.add_argument('codecs', nargs='+')
    p.add_argument('--window', type=float, default=1.0)
    p.add_argument('--every', type=int, default=1)
    p.add_argument('--json')
    a = p.parse_args()
    dataset = trajcat.load_dataset(a.data, observations=False)
    n = max(1, round(a.fs * a.window))
    report = {'data': a.data, 'fs': a.fs, 'steps': n, 'every': a.every, 'codecs': {}}
    print('codec,levels,' + ','.join(f'nmse_dim{d}' for d in range(dataset.episodes[0].actions.shape[1])))
    for path in a.codecs:
        codec = trajcat.codecs.load(path)
        if codec.name != 'vq':
            sys.exit(f'{path}: not a VQ codec ({codec.name})')
        rows = level_errors(codec, dataset, a.fs, n, a.every)
        report['codecs'][path] = rows
        for r in rows:
            print(f"{path},{r['levels']}," + ','.join(f'{v:.4f}' for v in r['nmse']))
    if a.json:
        write_json(a.json, report)


if __name__ == '__main__':
    main()
