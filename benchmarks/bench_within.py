"""Disk targets (issue 13): time, length, certified gap, and what a 10x longer run reaches.

Targets uniform in a 16 x 10 box (one instance per size, seed + n), radius 1, start = goal =
(0, 0, 0), the same within = delta for all. The solve is timed without its bound ("time s",
"CPU s"), the bound on its own ("bound s": the first-touch GDIP bound of
dubtour.bound_disks for ``--order given``, and over every order, Held-Karp over cells
(dubtour.bound_cells_hk), for a free order up to 10 targets; "old gap" the widened interval
bound, over all orders up to 10 targets in a free order). Each instance is solved with the
defaults, then with the *longer run*: the fixed-order disk programme (dubtour.within) at 48
boundary points x 64 headings per disk instead of 24 x 32, so each link prices 16x the pairs.
That run costs about 10x the default's CPU time (its time is printed next to it); the order
search and the rest are as in the default run.

    PYTHONPATH=src python benchmarks/bench_within.py --sizes 6,10,20,30 --deltas 0.25,0.5,1

``--long 6,10`` runs the longer run only at those sizes (default: every size; ``--long ""``:
none). Times are wall-clock and process CPU seconds (the kernel splits big batches over the
cores, so CPU can exceed wall); the load average is printed before and after.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import subprocess
import time
from pathlib import Path

import numpy as np

from dubtour import Target, solve_mission, within
from dubtour.bound import fixed_order_bound
from dubtour.bound_cells_hk import free_order_disk_bound
from dubtour.bound_disks import disk_bound
from dubtour.order import free_order_bound

#: The longer run's programme samples per disk (the defaults are within.POSITIONS, HEADINGS).
LONG_POSITIONS, LONG_HEADINGS = 48, 64


@contextlib.contextmanager
def longer_run():
    """The disk programme at LONG_POSITIONS x LONG_HEADINGS while inside."""
    saved = within.POSITIONS, within.HEADINGS
    within.POSITIONS, within.HEADINGS = LONG_POSITIONS, LONG_HEADINGS
    try:
        yield
    finally:
        within.POSITIONS, within.HEADINGS = saved


def instance(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed + n)
    return np.column_stack([rng.uniform(0, 16, n), rng.uniform(0, 10, n)])


def timed(targets, order, bound=True):
    t0, c0 = time.perf_counter(), time.process_time()
    res = solve_mission((0, 0, 0), None, targets, 1.0, order=order, bound=bound)
    return res, time.perf_counter() - t0, time.process_time() - c0


def bounded(res, targets, order):
    """The lower bound solve_mission reports for this result, timed on its own: the
    first-touch GDIP bound (for a free order over every order: Held-Karp over cells up to
    10 targets), or the
    widened interval bound where that is larger; and the widened bound alone."""
    t0 = time.perf_counter()
    if order == "optimize":
        old = free_order_bound((0, 0, 0), (0, 0, 0), targets, 1.0)
        new = free_order_disk_bound((0, 0, 0), (0, 0, 0), targets, 1.0, res.length)
        lb = old if new is None or (old is not None and old > new) else new
    else:
        lb = disk_bound((0, 0, 0), (0, 0, 0), targets, 1.0, res.length)
        old = fixed_order_bound((0, 0, 0), (0, 0, 0), targets, 1.0)
    return lb, old, time.perf_counter() - t0


def load() -> str:
    return ", ".join(f"{v:.2f}" for v in os.getloadavg())


def commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, cwd=Path(__file__).parent).stdout.strip()
    except OSError:
        return "?"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="6,10,20,30")
    ap.add_argument("--deltas", default="0.25,0.5,1")
    ap.add_argument("--order", default="optimize")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--long", default=None, help="sizes that get the longer run (default all)")
    args = ap.parse_args()
    sizes = [int(v) for v in args.sizes.split(",")]
    long_sizes = sizes if args.long is None else [int(v) for v in args.long.split(",") if v]
    print(f"commit {commit()}, {os.cpu_count()} cores, load average {load()} (1, 5, 15 min)")
    print("| n | δ | order | time s | CPU s | length | bound s | lower bound | gap | old gap | "
          "10× length | 10× CPU s | default above 10× |")
    print("|---|---|-------|--------|-------|--------|---------|-------------|-----|---------|"
          "------------|-----------|-------------------|")
    for n in sizes:
        xy = instance(n, args.seed)
        for delta in (float(v) for v in args.deltas.split(",")):
            ts = [Target(float(x), float(y), within=delta) for x, y in xy]
            res, wall, cpu = timed(ts, args.order, bound=False)
            bound, old, bound_s = bounded(res, ts, args.order)

            def pct(b, length=res.length):
                return "–" if b is None else f"{100 * (length - b) / length:.2f} %"

            lb = "–" if bound is None else f"{bound:.4f}"
            row = (f"| {n} | {delta:g} | {args.order} | {wall:.2f} | {cpu:.2f} | "
                   f"{res.length:.4f} | {bound_s:.2f} | {lb} | {pct(bound)} | {pct(old)} |")
            if n in long_sizes:
                with longer_run():
                    ref, _, ref_cpu = timed(ts, args.order, bound=False)
                above = (res.length - ref.length) / ref.length
                row += f" {ref.length:.4f} | {ref_cpu:.1f} | {100 * above:+.3f} % |"
            else:
                row += " – | – | – |"
            print(row, flush=True)
    print(f"load average {load()} (1, 5, 15 min) at the end")


if __name__ == "__main__":
    main()
