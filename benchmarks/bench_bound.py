"""How tight the certified lower bound is: the floors alone (the bound before the Dubins
interval problem), the floors and the DIP on the same 64 intervals, and the default (DIP links,
16 intervals refined where the optimum lies); and what each costs.

    python benchmarks/bench_bound.py [--sizes 5,10,20,50] [--spacings 2,6] [--seeds 3]
                                     [--free 5,8] [--kinds]

Fixed order: ``n`` targets uniform in a square of side s r sqrt(n) for each spacing s, free
headings (``--kinds``: short segments, look-aheads, windows and fixed headings among them),
start at the origin heading east, goal at the origin heading west, flown in the best
straight-line order (LKH-3 on the distances), so that consecutive targets are about s r apart.
The tour is solve_mission's; the gap is (tour - bound) / tour, an upper bound on how far the
tour is from the optimum. Free order (``--free``): the same targets at spacing 2,
solve_mission(order="optimize") and free_order_bound (Held–Karp over 32 intervals per target,
no refinement). Gaps: mean (min-max) over the seeds, in per cent; times of the bound alone,
medians, in seconds.
"""

from __future__ import annotations

import argparse
import os
import time

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

from dubtour import Target, solve_mission  # noqa: E402
from dubtour.order import fixed_order_bound, free_order_bound, straight_line_order  # noqa: E402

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


def gaps(bounds, lengths) -> str:
    g = [100 * (1 - b / L) for b, L in zip(bounds, lengths, strict=True)]
    return f"{np.mean(g):.2f} ({min(g):.2f}-{max(g):.2f})"


def measure(label, lengths, runs) -> None:
    """runs: (bounds, times) per method."""
    cells = [f"{gaps(b, lengths)} | {np.median(t):.3f}" if b else "- | -" for b, t in runs]
    print(f"| {label} | " + " | ".join(cells) + " |", flush=True)


METHODS = {"floors, 64 intervals": dict(k=64, interval_links=False, rounds=0),
           "floors + DIP, 64 intervals": dict(k=64, rounds=0),
           "default (DIP, refined)": {}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="5,10,20,50")
    ap.add_argument("--spacings", default="2,6")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--free", default="5,8")
    ap.add_argument("--kinds", action="store_true")
    a = ap.parse_args()
    print("| instance | " + " | ".join(f"gap % {m} | time s" for m in METHODS) + " |")
    print("|---|" + "---|---|" * len(METHODS))
    for spacing in (float(s) for s in a.spacings.split(",")):
        for n in (int(s) for s in a.sizes.split(",")):
            lengths, runs = [], [([], []) for _ in METHODS]
            for seed in range(a.seeds):
                drawn = instance(n, spacing, seed, a.kinds)
                flown = [drawn[i] for i in straight_line_order(START, GOAL, drawn)]
                lengths.append(solve_mission(START, GOAL, flown, 1.0).length)
                for (bounds, times), kw in zip(runs, METHODS.values(), strict=True):
                    b, t = timed(fixed_order_bound, START, GOAL, flown, 1.0, **kw)
                    bounds.append(b)
                    times.append(t)
            measure(f"fixed order, n = {n}, ~{spacing:g} r apart", lengths, runs)
    free = {"floors": dict(interval_links=False), "floors + DIP": {}}
    for n in (int(s) for s in a.free.split(",") if s):
        lengths, runs = [], [([], []) for _ in free]
        for seed in range(a.seeds):
            targets = instance(n, 2.0, seed, a.kinds)
            lengths.append(solve_mission(START, GOAL, targets, 1.0, order="optimize").length)
            for (bounds, times), kw in zip(runs, free.values(), strict=True):
                b, t = timed(free_order_bound, START, GOAL, targets, 1.0, **kw)
                bounds.append(b)
                times.append(t)
        measure(f"free order, n = {n}, ~2 r apart (32 intervals; no refinement)", lengths,
                runs + [([], [])])


if __name__ == "__main__":
    main()
