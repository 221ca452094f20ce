"""The measurements behind four of the order search's settings, each side by side in one run.

    python benchmarks/bench_order_choices.py [--studies headings,bound,limit,draft]

- ``headings``: sampled headings per target for the order search (dubtour.order's
  ``default_headings``). Targets about 2 r apart (benchmarks/bench_bound.py's instances, seeds
  0-3); each order found on k = 32, 64, 128 headings (Held–Karp up to 8 targets, LKH-3 beyond,
  as the search chose them when this was measured) is flown by the chain; the excess of each
  over the best of the three.
- ``bound``: intervals per target of the bound over all orders (``free_order_bound``'s ``k``):
  its time and the certified gap of the searched tour, on two 10-target instances of
  bench_order.py's end-to-end run (spacing 2, seed 1; spacing 1, seed 0).
- ``limit``: what ``time_limit`` gives on 100 targets 2 r apart: wall time and length.
- ``draft``: a quick solve (``refine=False``, 20 targets) with and without its certified
  bound (``bound=False``), the page's drafts: medians of 20 calls each, alternating.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_bound import GOAL, START, instance  # noqa: E402

from dubtour import Target, solve_mission  # noqa: E402
from dubtour.order import (  # noqa: E402
    _lkh_order,
    build_graph,
    exact_order,
    free_order_bound,
    improve,
)
from dubtour.words import parse_words  # noqa: E402

WORDS = parse_words("all")


def square(n: int, spacing: float, seed: int) -> list[Target]:
    """bench_order.py's end-to-end instance: uniform in a square of side spacing r sqrt(n)."""
    rng = np.random.default_rng(seed)
    side = spacing * np.sqrt(n)
    return [Target(*rng.uniform(-side / 2, side / 2, 2)) for _ in range(n)]


def headings_study() -> None:
    print("headings: excess of each k's order (flown by the chain) over the best of the three")
    for n in (8, 10, 12):
        for seed in range(4):
            targets = instance(n, 2.0, seed, False)
            row = []
            for k in (32, 64, 128):
                t0 = time.perf_counter()
                graph = build_graph(np.array(START), np.array(GOAL), targets, 1.0, WORDS, k)
                if n <= 8:
                    order = exact_order(graph)[1]
                else:
                    order = improve(graph, _lkh_order(graph, 0, runs=1, time_limit=None),
                                    None)[1]
                tour = solve_mission(START, GOAL, [targets[i] for i in order], 1.0,
                                     bound=False)
                row.append((tour.length, time.perf_counter() - t0))
            best = min(length for length, _ in row)
            method = "Held-Karp" if n <= 8 else "LKH-3"
            print(f"  n={n:>2} seed {seed} {method:>9}: " + "  ".join(
                f"k{k} {100 * (length / best - 1):6.2f}% {dt:5.2f}s"
                for k, (length, dt) in zip((32, 64, 128), row, strict=True)))


def bound_study() -> None:
    print("bound: free_order_bound's intervals per target, time and certified gap")
    for spacing, seed in ((2.0, 1), (1.0, 0)):
        targets = square(10, spacing, seed)
        tour = solve_mission(START, None, targets, 1.0, order="optimize", bound=False)
        for k in (32, 64, 128):
            t0 = time.perf_counter()
            low = free_order_bound(START, START, targets, 1.0, k)
            dt = time.perf_counter() - t0
            print(f"  spacing {spacing:g} seed {seed}, k={k:>3}: {dt:5.2f} s, bound "
                  f"{low:.6f}, gap {100 * (tour.length - low) / tour.length:5.2f}% "
                  f"(tour {tour.length:.6f})")


def limit_study() -> None:
    print("limit: 100 targets 2 r apart, back to the start")
    targets = square(100, 2.0, 0)
    for limit in (None, 2.0, 5.0):
        t0 = time.perf_counter()
        tour = solve_mission(START, None, targets, 1.0, order="optimize", time_limit=limit)
        print(f"  time_limit={limit}: returned after {time.perf_counter() - t0:5.2f} s, "
              f"length {tour.length:.6f}")


def draft_study() -> None:
    print("draft: 20 targets, refine=False, medians of 20 calls")
    rng = np.random.default_rng(3)
    targets = [Target(*rng.uniform(-4000, 4000, 2), approach=float(rng.uniform(0, 200)),
                      depart=float(rng.uniform(0, 200))) for _ in range(20)]
    ends = (0.0, 0.0, np.pi / 2), (0.0, -1.0, -np.pi / 2)
    times = {True: [], False: []}
    for _ in range(21):
        for bound in (True, False):
            t0 = time.perf_counter()
            solve_mission(*ends, targets, 150.0, samples=72, refine=False, rounds=0,
                          bound=bound)
            times[bound].append(time.perf_counter() - t0)
    with_it, without = (1e3 * float(np.median(times[b][1:])) for b in (True, False))
    print(f"  with the bound {with_it:.1f} ms, without {without:.1f} ms "
          f"(the bound {100 * (1 - without / with_it):.0f}% of the call)")


STUDIES = {"headings": headings_study, "bound": bound_study, "limit": limit_study,
           "draft": draft_study}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--studies", default=",".join(STUDIES))
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f}")
    for name in args.studies.split(","):
        STUDIES[name]()


if __name__ == "__main__":
    main()
