"""Disk targets (issue 13): time, length and certified gap on random instances.

Targets uniform in a 16 x 10 box, radius 1, start = goal = (0, 0, 0), within = delta for all.

    PYTHONPATH=src python benchmarks/bench_within.py --sizes 6,10,20 --deltas 0.25,0.5,1
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from dubtour import Target, solve_mission


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="6,10,20")
    ap.add_argument("--deltas", default="0.25,0.5,1")
    ap.add_argument("--order", default="optimize")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    print("| n | delta | order | time s | length | lower bound | gap |")
    print("|---|-------|-------|--------|--------|-------------|-----|")
    for n in (int(v) for v in args.sizes.split(",")):
        rng = np.random.default_rng(args.seed + n)
        xy = np.column_stack([rng.uniform(0, 16, n), rng.uniform(0, 10, n)])
        for delta in (float(v) for v in args.deltas.split(",")):
            ts = [Target(float(x), float(y), within=delta) for x, y in xy]
            t0 = time.perf_counter()
            res = solve_mission((0, 0, 0), None, ts, 1.0, order=args.order)
            dt = time.perf_counter() - t0
            lb = "-" if res.lower_bound is None else f"{res.lower_bound:.4f}"
            gap = "-" if res.gap is None else f"{100 * res.gap:.1f} %"
            print(f"| {n} | {delta:g} | {args.order} | {dt:.2f} | {res.length:.4f} | {lb} | "
                  f"{gap} |", flush=True)


if __name__ == "__main__":
    main()
