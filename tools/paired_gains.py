#!/usr/bin/env python3
"""Paired transfer gains from a results directory (README, "Task-blind variants").

    python3 tools/paired_gains.py RESULTS_DIR ENV METHOD:BASELINE [METHOD:BASELINE ...]

For each pair, the gain of every seed is the method's mean extrinsic return
over all episodes (the `return` column of `<env>/<method>/seed-<n>.csv`)
minus the baseline's on the same seed, as `cadent sweep` defines transfer
gain (docs/METHODS.md §7). Printed: the mean gain over the seeds both ran and
its 95% percentile-bootstrap interval (seeds resampled with replacement,
10,000 resamples, a fixed seed, so the output is reproducible).
Standard library only.
"""
import csv
import glob
import os
import random
import sys


def mean_returns(root, env, method):
    out = {}
    for path in glob.glob(os.path.join(root, env, method, "seed-*.csv")):
        name = os.path.basename(path)
        if name.endswith(".eval.csv"):
            continue
        seed = int(name[len("seed-"):-len(".csv")])
        with open(path, newline="") as f:
            rets = [float(r["return"]) for r in csv.DictReader(f)]
        out[seed] = sum(rets) / len(rets)
    return out


def interval(gains, resamples=10000, level=0.95, seed=0):
    rng = random.Random(seed)
    n = len(gains)
    means = sorted(
        sum(gains[rng.randrange(n)] for _ in range(n)) / n for _ in range(resamples)
    )
    lo = means[int((1 - level) / 2 * resamples)]
    hi = means[int((1 + level) / 2 * resamples) - 1]
    return lo, hi


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    root, env = sys.argv[1], sys.argv[2]
    print("| env | comparison | seeds | gain (mean return, all episodes) | 95% CI |")
    print("|---|---|---|---|---|")
    for pair in sys.argv[3:]:
        m, b = pair.split(":")
        a, c = mean_returns(root, env, m), mean_returns(root, env, b)
        seeds = sorted(set(a) & set(c))
        if not seeds:
            sys.exit(f"{env}: no seeds of both {m} and {b} under {root}")
        gains = [a[s] - c[s] for s in seeds]
        lo, hi = interval(gains)
        g = sum(gains) / len(gains)
        print(f"| {env} | {m} − {b} | {len(seeds)} | {g:+.2f} | [{lo:+.2f}, {hi:+.2f}] |")


if __name__ == "__main__":
    main()
