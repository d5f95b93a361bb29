"""Closed-loop evaluation reports (`trajcat eval --json`) as one table: per report its
successes, rate and failure types, and per group (the file name without its "-seedN") the
mean success over seeds with the per-seed spread and summed failure types.

    /usr/bin/python3 bench/eval_reports_table.py REPORT.json... [--json OUT]

Prints a Markdown table; --json writes the same rows (json_report.write_json)."""
import argparse, json, os, re, sys
from collections import defaultdict

sys.path.insert(0, os.path.dirname(__file__))
from json_report import write_json  # noqa: E402


def load(path):
    with open(path) as f:
        r = json.load(f)
    return {'file': path, 'task': r['task'], 'fs': r['fs'], 'episodes': r['episodes'],
            'successes': r['successes'], 'success_rate': r['success_rate'],
            'failures': r.get('failures', {})}


def group_of(path):
    return re.sub(r'-seed\d+$', '', os.path.splitext(os.path.basename(path))[0])


def main():
    p = argparse.ArgumentParser()
    p.add_argument('reports', nargs='+')
    p.add_argument('--json')
    a = p.parse_args()
    rows = [load(path) for path in a.reports]
    groups = defaultdict(list)
    for r in rows:
        groups[group_of(r['file'])].append(r)
    print('| group | seeds | mean success % | per seed % | failures (summed) |')
    print('|---|---|---|---|---|')
    summary = []
    for name, rs in groups.items():
        rates = [100.0 * r['success_rate'] for r in rs]
        failures = defaultdict(int)
        for r in rs:
            for k, v in r['failures'].items():
                failures[k] += v
        mean = sum(rates) / len(rates)
        print(f"| {name} | {len(rs)} | {mean:.1f} | {', '.join(f'{x:.0f}' for x in rates)} | "
              f"{', '.join(f'{k} {v}' for k, v in sorted(failures.items()))} |")
        summary.append({'group': name, 'seeds': len(rs), 'mean_success_pct': mean,
                        'per_seed_pct': rates, 'failures': dict(failures)})
    if a.json:
        write_json(a.json, {'reports': rows, 'groups': summary})


if __name__ == '__main__':
    main()
