#!/usr/bin/env python3
"""Plant / background strata over every split of a benchmark's plants into calibration and test.

    python3 bench/plant_strata_splits.py PLANTNERF PLANTS_DIR OUT_DIR plant_000 plant_001 ... [--cal 3]

For each way of choosing --cal calibration plants among the given plants (the others test), runs
`plantnerf -q coverage --cal-plants <cal> --plants <test> -o OUT_DIR/splitNN.json` (default
`--calibrate-on plant`; the plants need plant flags: residuals.bin v3, or v2 region labels) and
prints a Markdown table of the strata coverage (mean, sd, range over the splits, and how many
splits land within ±1.5 pp of the target). docs/results.md ("Calibration on plant rays") has its output.
"""
import argparse
import itertools
import json
import os
import statistics
import subprocess

ALPHAS = [0.05, 0.10, 0.15, 0.20]
ROWS = [("plant", "plant", "plant rays"), ("background", "background", "background rays"),
        ("plant_pooled_q", "plant", "all rays (pooled)"),
        ("background_pooled_q", "background", "all rays (pooled)")]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("plantnerf")
    ap.add_argument("plants_dir")
    ap.add_argument("out_dir")
    ap.add_argument("plants", nargs="+")
    ap.add_argument("--cal", type=int, default=3, help="calibration plants per split")
    a = ap.parse_args()
    os.makedirs(a.out_dir, exist_ok=True)
    rows = []
    for k, cal in enumerate(itertools.combinations(a.plants, a.cal)):
        test = [p for p in a.plants if p not in cal]
        out = os.path.join(a.out_dir, f"split{k:02d}.json")
        subprocess.run([a.plantnerf, "-q", "coverage", "--cal-plants",
                        *[os.path.join(a.plants_dir, p) for p in cal], "--plants",
                        *[os.path.join(a.plants_dir, p) for p in test], "-o", out],
                       check=True, stdout=subprocess.DEVNULL)
        j = json.load(open(out))
        rows.append({x["stratum"]: [r["coverage"] for r in x["at_alpha"]] for x in j["strata"]})
    n = len(rows)
    print(f"| stratum | q̂ from | α | target % | mean over {n} splits % | sd | min–max % | "
          "splits within ±1.5 pp |")
    print("|---|---|---|---|---|---|---|---|")
    for name, label, source in ROWS:
        for i, alpha in enumerate(ALPHAS):
            v = [100 * r[name][i] for r in rows]
            t = 100 * (1 - alpha)
            within = sum(1 for x in v if abs(x - t) <= 1.5)
            sd = statistics.stdev(v) if len(v) > 1 else float("nan")
            print(f"| {label} | {source} | {alpha:.2f} | {t:.0f} | {statistics.mean(v):.2f} | "
                  f"{sd:.2f} | {min(v):.1f}–{max(v):.1f} | {within}/{n} |")


if __name__ == "__main__":
    main()
