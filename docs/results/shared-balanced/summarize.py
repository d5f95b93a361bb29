#!/usr/bin/python3
"""Held-out NMSE of the balanced shared tokenizer beside the unbalanced one and the per-task
ones (docs/results/shared-tokenizer/recon/), from the eval-recon JSON files.

Usage: summarize.py BALANCED_RECON_DIR OUT_DIR  (writes OUT_DIR/summary.csv and summary.md)"""
import csv
import json
import os
import sys

RATES = ["10", "16.7", "20", "25", "40", "50"]
HERE = os.path.dirname(os.path.abspath(__file__))
BASE = os.path.join(HERE, "..", "shared-tokenizer", "recon")
ROWS = [("lift", "own", "own task (lift sweep)", BASE),
        ("lift", "shared", "shared (three tasks)", BASE),
        ("lift", "balanced", "shared, --balance files", None),
        ("stack", "shared", "shared (three tasks)", BASE),
        ("stack", "balanced", "shared, --balance files", None),
        ("place", "own", "own task (place sweep)", BASE),
        ("place", "shared", "shared (three tasks)", BASE),
        ("place", "balanced", "shared, --balance files", None)]


def main():
    balanced_dir, out_dir = sys.argv[1], sys.argv[2]
    records, lines = [], ["| task | tokenizer | " + " | ".join(r + " Hz" for r in RATES) + " |",
                          "|---|---|" + "---|" * len(RATES)]
    for task, name, label, folder in ROWS:
        cells = []
        for fs in RATES:
            path = os.path.join(folder or balanced_dir, f"{name}-{task}-{fs}hz.json")
            if not os.path.exists(path):
                cells.append("–")
                continue
            r = json.load(open(path))["results"][0]
            records.append([task, name, fs, int(r["seen_in_training"]), r["nmse"], r["mae"],
                            r["max_abs"]])
            cells.append(f"{r['nmse']:.2e}")
        lines.append(f"| {task} | {label} | " + " | ".join(cells) + " |")
    with open(os.path.join(out_dir, "summary.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["task", "tokenizer", "fs", "seen_in_training", "nmse", "mae", "max_abs"])
        w.writerows(records)
    with open(os.path.join(out_dir, "summary.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
