"""Aggregates the raw lines of bench/compare_reference.sh into a Markdown table, a CSV and a JSON
file: python3 bench/compare_reference_table.py RAW OUT_DIR.

RAW lines: `impl|round|config|payload`, payload a JSON object (trajcat, baseline) or the
`key=value` line of ref_cat.py plus `encode_b1_ms=...` (reference). Figures are medians over
rounds; ratios are medians of the per-round ratios."""
import csv, json, math, os, statistics, sys


def parse(payload):
    payload = payload.strip()
    if payload.startswith('{'):
        return json.loads(payload)
    out = {}
    for item in payload.split():
        k, v = item.split('=', 1)
        out[k] = float(v)
    return out


def main(raw_path, out_dir):
    runs = {}  # (impl, config) -> {round: dict}
    order = []
    for line in open(raw_path):
        impl, rnd, cfg, payload = line.rstrip('\n').split('|', 3)
        runs.setdefault((impl, cfg), {})[int(rnd)] = parse(payload)
        if cfg not in order:
            order.append(cfg)
    med = statistics.median
    def best(key):
        values = [r[key] for (impl, _), rs in runs.items() if impl == 'trajcat'
                  for r in rs.values() if key in r]
        return max(values) if values else float('nan')

    blas_peak = best('gemm_peak_gflops')  # at::mm: libtorch's BLAS, the reference's products
    linear_peak = best('linear_peak_gflops')  # nn::linear: trajcat's products (oneDNN)
    peak = blas_peak if math.isnan(linear_peak) else linear_peak
    rows = []
    for cfg in order:
        t = runs[('trajcat', cfg)]
        ref = runs[('reference', cfg)]
        base = runs.get(('baseline', cfg))
        rounds = sorted(set(t) & set(ref))

        def m(rs, key):
            return med([rs[r][key] for r in rounds])

        def ratio(a, b, key):
            return med([a[r][key] / b[r][key] for r in rounds])

        row = {
            'config': cfg,
            'rounds': len(rounds),
            'trajcat_samples_per_s': m(t, 'samples_per_s'),
            'reference_samples_per_s': m(ref, 'samples_per_s'),
            'train_ratio': ratio(t, ref, 'samples_per_s'),
            'trajcat_encode_b1_ms': m(t, 'encode_b1_ms'),
            'reference_encode_b1_ms': m(ref, 'encode_b1_ms'),
            'encode_time_ratio': ratio(t, ref, 'encode_b1_ms'),
            'trajcat_decode_b1_ms': m(t, 'decode_b1_ms'),
            'reference_decode_b1_ms': m(ref, 'decode_b1_ms'),
            'decode_time_ratio': ratio(t, ref, 'decode_b1_ms'),
            'trajcat_train_gflops': m(t, 'train_gflops'),
            'gemm_peak_gflops': blas_peak,
            'linear_peak_gflops': linear_peak,
            'trajcat_params': t[rounds[0]]['params'],
            'reference_params': int(ref[rounds[0]]['params']),
        }
        row['train_fraction_of_peak'] = row['trajcat_train_gflops'] / peak
        row['reference_train_gflops'] = row['trajcat_train_gflops'] / row['train_ratio']
        if base:
            row['baseline_samples_per_s'] = m(base, 'samples_per_s')
            row['baseline_encode_b1_ms'] = m(base, 'encode_b1_ms')
            row['baseline_decode_b1_ms'] = m(base, 'decode_b1_ms')
            row['baseline_train_ratio'] = ratio(base, ref, 'samples_per_s')
            row['baseline_decode_time_ratio'] = ratio(base, ref, 'decode_b1_ms')
            row['speedup_train_vs_baseline'] = ratio(t, base, 'samples_per_s')
            row['speedup_decode_vs_baseline'] = ratio(base, t, 'decode_b1_ms')
        rows.append(row)

    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, 'compare_reference.json'), 'w') as f:
        json.dump({'gemm_peak_gflops': blas_peak, 'linear_peak_gflops': linear_peak, 'rows': rows,
                   'raw': [l.rstrip('\n') for l in open(raw_path)]}, f, indent=1)
    keys = sorted({k for r in rows for k in r}, key=lambda k: (k != 'config', k))
    with open(os.path.join(out_dir, 'compare_reference.csv'), 'w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow(r)

    has_base = any('baseline_samples_per_s' in r for r in rows)
    print(f"fp32 GEMM peak, 2 threads, best of 256..1024: libtorch's at::mm {blas_peak:.1f} "
          f"GFLOP/s, trajcat's nn::linear {linear_peak:.1f} GFLOP/s (the % below)\n")
    head = '| config | training samples/s: trajcat / ref (ratio) | '
    head += 'encode b1 ms: trajcat / ref (ratio) | decode b1 ms: trajcat / ref (ratio) | '
    head += 'trajcat GFLOP/s (% of peak) |'
    if has_base:
        head += ' before: train samples/s, decode ms (train ratio, decode ratio) |'
    print(head)
    print('|' + '---|' * (head.count('|') - 1))
    for r in rows:
        line = (f"| {r['config']} | {r['trajcat_samples_per_s']:.1f} / "
                f"{r['reference_samples_per_s']:.1f} ({r['train_ratio']:.2f}×) | "
                f"{r['trajcat_encode_b1_ms']:.2f} / {r['reference_encode_b1_ms']:.2f} "
                f"({r['encode_time_ratio']:.2f}×) | {r['trajcat_decode_b1_ms']:.2f} / "
                f"{r['reference_decode_b1_ms']:.2f} ({r['decode_time_ratio']:.2f}×) | "
                f"{r['trajcat_train_gflops']:.1f} ({100 * r['train_fraction_of_peak']:.0f}%) |")
        if has_base and 'baseline_samples_per_s' in r:
            line += (f" {r['baseline_samples_per_s']:.1f}, {r['baseline_decode_b1_ms']:.2f} "
                     f"({r['baseline_train_ratio']:.2f}×, {r['baseline_decode_time_ratio']:.2f}×) |")
        print(line)


if __name__ == '__main__':
    main(sys.argv[1], sys.argv[2])
