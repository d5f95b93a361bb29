#!/usr/bin/env python3
"""Held-out NMSE per rate of train-tokenizer runs, from their metrics JSONL, as one CSV.

    python3 bench/tokenizer_runs_table.py NAME=RUN.metrics.jsonl ... > table.csv

One row per run, validation step and validated rate: the held-out nmse (against the recorded
actions) and nmse_clipped and mae as train-tokenizer computed them, and the mean training
reconstruction loss per action dimension over the last 10% of steps before that validation (on
augmented training windows). `--last` keeps each run's final validation only.
"""
import csv
import json
import sys


def rows_of(name, path, last_only):
    records = [json.loads(line) for line in open(path) if line.strip()]
    train = [r for r in records if "rec" in r]
    out = []
    for r in records:
        if "val" not in r:
            continue
        step = r["step"]
        window = [t["rec"] for t in train if step - max(1, step // 10) < t["step"] <= step]
        dims = len(r["val"][0]["dim_mse"]) if r["val"] and "dim_mse" in r["val"][0] else 1
        for m in r["val"]:
            out.append({
                "run": name,
                "step": step,
                "fs": m["fs"],
                "nmse": m["nmse"],
                "nmse_clipped": m.get("nmse_clipped", ""),
                "mae": m.get("mae", ""),
                "train_rec_per_dim": sum(window) / len(window) / dims if window else "",
            })
    if last_only and out:
        final = out[-1]["step"]
        out = [o for o in out if o["step"] == final]
    return out


def main(argv):
    last_only = "--last" in argv
    runs = [a for a in argv if a != "--last"]
    if not runs:
        sys.exit(__doc__)
    writer = None
    for spec in runs:
        name, _, path = spec.partition("=")
        for row in rows_of(name, path, last_only):
            if writer is None:
                writer = csv.DictWriter(sys.stdout, fieldnames=list(row))
                writer.writeheader()
            writer.writerow(row)


if __name__ == "__main__":
    main(sys.argv[1:])
