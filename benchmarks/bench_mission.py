"""Multi-target missions: time against the number of targets, and the gap to a fine programme.

    python benchmarks/bench_mission.py [--sizes 5,20,100,700] [--fine 360] [--seed 0]

For each size: random targets (uniform in a square whose side grows like sqrt(n), so the
density is constant; approach and depart in [0, 1] radius; free headings), solved by
dubtour.solve_mission (the fixed-order chain solver: docs/order.md), beside the coarse
dynamic programme alone on ``--fine`` headings per target (``refine=False``; targets close to
a neighbour get more), both timed in the same run. The gap is (ours - fine) / fine: negative
means ours is shorter. Single core (thread pools limited to one thread).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

from dubtour import Target, solve_mission  # noqa: E402


def targets(n: int, rng) -> list[Target]:
    side = 10.0 * np.sqrt(n)
    return [Target(*rng.uniform(-side, side, 2), approach=float(rng.uniform(0, 1)),
                   depart=float(rng.uniform(0, 1))) for _ in range(n)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="5,20,100,700")
    ap.add_argument("--fine", type=int, default=360)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}, NumPy {np.__version__}")
    print(f"{'targets':>7s} {'ours s':>8s} {'ours length':>16s} {'fine DP s':>9s} "
          f"{'fine DP length':>16s} {'gap (rel)':>10s}")
    for n in (int(v) for v in args.sizes.split(",")):
        rng = np.random.default_rng(args.seed + n)
        ts = targets(n, rng)
        start, goal = (0.0, 0.0, 0.0), (0.0, 0.0, np.pi)
        t0 = time.perf_counter()
        ours = solve_mission(start, goal, ts, 1.0)
        t1 = time.perf_counter()
        fine = solve_mission(start, goal, ts, 1.0, samples=args.fine, refine=False)
        t2 = time.perf_counter()
        gap = (ours.length - fine.length) / fine.length
        print(f"{n:7d} {t1 - t0:8.2f} {ours.length:16.6f} {t2 - t1:9.2f} {fine.length:16.6f} "
              f"{gap:10.2e}")


if __name__ == "__main__":
    main()
