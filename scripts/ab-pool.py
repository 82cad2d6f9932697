#!/usr/bin/env python3
"""Pool several runs of scripts/ab-round-trip.sh: the median of every per-round B/A
ratio (p50 and p99) across the saved outputs, with a bootstrap 95 % interval (rounds
resampled with replacement, 2000 times, fixed seed).

    scripts/ab-round-trip.sh A B 41 100 > set1.txt   # … as many sets as wanted
    scripts/ab-pool.py set1.txt set2.txt …
"""
import random
import statistics
import sys


def rounds(path):
    """(p50 ratio, p99 ratio) of each round in one output (lines `A i p50 p99`)."""
    runs = {}
    for line in open(path):
        f = line.split()
        if len(f) == 4 and f[0] in "AB" and f[1].isdigit():
            runs[(f[0], int(f[1]))] = (int(f[2]), int(f[3]))
    return [
        (runs[("B", i)][0] / runs[("A", i)][0], runs[("B", i)][1] / runs[("A", i)][1])
        for (side, i) in runs
        if side == "A" and ("B", i) in runs
    ]


def interval(values, rng, n=2000):
    meds = sorted(statistics.median(rng.choices(values, k=len(values))) for _ in range(n))
    return meds[int(0.025 * n)], meds[int(0.975 * n) - 1]


def main(paths):
    if not paths:
        sys.exit(__doc__)
    pooled = [r for p in paths for r in rounds(p)]
    if not pooled:
        sys.exit("ab-pool: no rounds in " + ", ".join(paths))
    rng = random.Random(1)
    print(f"{len(pooled)} rounds from {len(paths)} file(s)")
    for k, name in enumerate(("p50", "p99")):
        v = [r[k] for r in pooled]
        lo, hi = interval(v, rng)
        print(f"per-round B/A {name}: median {statistics.median(v):.3f} (95 % interval {lo:.3f}–{hi:.3f})")


if __name__ == "__main__":
    main(sys.argv[1:])
