"""How tight the certified lower bound is: the floors alone against the floors and the Dubins
interval problem (dubtour.order, ``interval_links``), and what each costs.

    python benchmarks/bench_bound.py [--sizes 5,10,20,50] [--spacings 2,6] [--seeds 3]
                                     [--free 5,8] [--intervals 64] [--kinds]

Fixed order: ``n`` targets uniform in a square of side s r sqrt(n) for each spacing s (about
s r apart), free headings (``--kinds``: short segments, windows and fixed headings among
them), start at the origin heading east, goal at the origin heading west; flown in the order
drawn. The tour is solve_mission's; the gap is (tour - bound) / tour, an upper bound on how
far the tour is from the optimum. Free order (``--free``): the same targets at spacing 2,
solve_mission(order="optimize") and free_order_bound (Held–Karp over 32 intervals per
target). Times are of the bound alone, medians over the seeds, in seconds.
"""

from __future__ import annotations

import argparse
import os
import time

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

from dubtour import Target, solve_mission  # noqa: E402
from dubtour.order import BOUND_INTERVALS, fixed_order_bound, free_order_bound  # noqa: E402

START, GOAL = (0.0, 0.0, 0.0), (0.0, 0.0, np.pi)


def instance(n: int, spacing: float, seed: int, kinds: bool) -> list[Target]:
    rng = np.random.default_rng(seed)
    side = spacing * np.sqrt(n)
    out = []
    for i in range(n):
        x, y = (float(v) for v in rng.uniform(0, side, 2))
        la, lb = (float(v) for v in rng.uniform(0, 0.4, 2)) if kinds else (0.0, 0.0)
        kind = i % 4 if kinds else 0
        if kind == 1:
            lo = float(rng.uniform(0, 2 * np.pi))
            out.append(Target(x, y, approach=la, depart=lb, window=(lo, lo + 2.0)))
        elif kind == 2:
            out.append(Target(x, y, approach=la, heading=float(rng.uniform(0, 2 * np.pi))))
        else:
            out.append(Target(x, y, approach=la, depart=lb))
    return out


def timed(f, *args, **kw):
    t = time.perf_counter()
    out = f(*args, **kw)
    return out, time.perf_counter() - t


def row(label, lengths, old, new, t_old, t_new):
    g_old = [1 - b / L for b, L in zip(old, lengths, strict=True)]
    g_new = [1 - b / L for b, L in zip(new, lengths, strict=True)]
    print(f"| {label} | {100 * np.mean(g_old):.1f} ({100 * min(g_old):.1f}-{100 * max(g_old):.1f})"
          f" | {100 * np.mean(g_new):.2f} ({100 * min(g_new):.2f}-{100 * max(g_new):.2f})"
          f" | {np.median(t_old):.3f} | {np.median(t_new):.3f} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="5,10,20,50")
    ap.add_argument("--spacings", default="2,6")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--free", default="5,8")
    ap.add_argument("--intervals", type=int, default=BOUND_INTERVALS)
    ap.add_argument("--kinds", action="store_true")
    a = ap.parse_args()
    k = a.intervals
    print("| instance | gap, floors % (min-max) | gap, with DIP % (min-max) | time floors s "
          "| time with DIP s |")
    print("|---|---|---|---|---|")
    for spacing in (float(s) for s in a.spacings.split(",")):
        for n in (int(s) for s in a.sizes.split(",")):
            lengths, old, new, t_old, t_new = [], [], [], [], []
            for seed in range(a.seeds):
                flown = instance(n, spacing, seed, a.kinds)
                lengths.append(solve_mission(START, GOAL, flown, 1.0).length)
                b, t = timed(fixed_order_bound, START, GOAL, flown, 1.0, k,
                             interval_links=False)
                old.append(b)
                t_old.append(t)
                b, t = timed(fixed_order_bound, START, GOAL, flown, 1.0, k)
                new.append(b)
                t_new.append(t)
            row(f"fixed order, n = {n}, ~{spacing:g} r apart", lengths, old, new, t_old, t_new)
    for n in (int(s) for s in a.free.split(",") if s):
        lengths, old, new, t_old, t_new = [], [], [], [], []
        for seed in range(a.seeds):
            targets = instance(n, 2.0, seed, a.kinds)
            lengths.append(solve_mission(START, GOAL, targets, 1.0, order="optimize").length)
            b, t = timed(free_order_bound, START, GOAL, targets, 1.0, interval_links=False)
            old.append(b)
            t_old.append(t)
            b, t = timed(free_order_bound, START, GOAL, targets, 1.0)
            new.append(b)
            t_new.append(t)
        row(f"free order, n = {n}, ~2 r apart", lengths, old, new, t_old, t_new)


if __name__ == "__main__":
    main()
