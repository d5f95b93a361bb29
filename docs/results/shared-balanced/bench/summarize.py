#!/usr/bin/env python3
"""Table of bench/run.sh's results: NMSE (and MAE) of CAT (the balanced shared tokenizer, K = 4,
28 numbers per second) and the DCT at 2-16 coefficients per dimension on each held-out set at its
own rate. Usage: summarize.py IN_DIR OUT_DIR (IN_DIR: out/results/heldout-bench)."""
import csv
import os
import sys

TASKS = ["lift", "stack", "place"]
RATES = ["10", "16.7", "20", "25", "40", "50"]


def rows(in_dir, task, rate):
    with open(os.path.join(in_dir, f"{task}-{rate}hz", "results.csv")) as f:
        return list(csv.DictReader(f))


def main(in_dir, out_dir):
    table = []
    for task in TASKS:
        for rate in RATES:
            for r in rows(in_dir, task, rate):
                codec = "cat" if r["codec"] == "cat" else f"dct M={r['knob'].split('=')[1]}"
                table.append({"task": task, "fs": rate, "codec": codec,
                              "size_per_s": float(r["size_per_s"]), "nmse": float(r["nmse"]),
                              "nmse_clipped": float(r["nmse_clipped"]), "mae": float(r["mae"]),
                              "chunks": int(r["chunks"])})
    with open(os.path.join(out_dir, "summary.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0].keys()))
        w.writeheader()
        w.writerows(table)
    codecs = ["cat", "dct M=2", "dct M=4", "dct M=8"]
    lines = ["| task | codec | numbers/s | " + " | ".join(f"{r} Hz" for r in RATES) + " |",
             "|---|---|---|" + "---|" * len(RATES)]
    for task in TASKS:
        for codec in codecs:
            cells = [next(x for x in table if x["task"] == task and x["fs"] == rate
                          and x["codec"] == codec) for rate in RATES]
            lines.append(f"| {task} | {codec} | {cells[0]['size_per_s']:g} | " +
                         " | ".join(f"{c['nmse']:.3g}" for c in cells) + " |")
        ratio = []
        for rate in RATES:
            cat = next(x for x in table if x["task"] == task and x["fs"] == rate and x["codec"] == "cat")
            dct = next(x for x in table if x["task"] == task and x["fs"] == rate and x["codec"] == "dct M=4")
            ratio.append(cat["nmse"] / dct["nmse"])
        lines.append(f"| {task} | cat / dct M=4 | | " + " | ".join(f"{x:.2f}×" for x in ratio) + " |")
    with open(os.path.join(out_dir, "summary.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
