"""Time per single-target tour for each method, side by side on the same problems.

    python benchmarks/bench_tour.py [--problems 200] [--seed 0] [--paper 40]

Methods: exact (default grid of 128 bracketing cells; "exact+bps" also asks for the breakpoint
report, which is worked out on first access), the paper's hybrid algorithm, and a dense grid of
10^4 headings using the same kernel. Also the vectorised batch
solver (solve_tours) on the same problems, per tour. Reports the median and the quartiles of
the wall time per problem, the median number of L evaluations, how often each method's
length exceeds exact's, and the exact/grid speed ratio measured in the same run. Run on one
core: thread pools are limited to one thread before NumPy is imported, and the compiled
core is asked for one thread (workers=1).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

import dubtour  # noqa: E402


def problems(n: int, seed: int):
    """Random problems: the three constraint cases in turn, all words, radius 1."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        s = np.r_[rng.uniform(-3, 3, 2), rng.uniform(0, 2 * np.pi)]
        g = np.r_[rng.uniform(-3, 3, 2), rng.uniform(0, 2 * np.pi)]
        t = rng.uniform(-3, 3, 2)
        case = k % 3
        if case == 0:
            la, lb = 0.0, 0.0
        elif case == 1:
            la, lb = rng.uniform(0, 1.5, 2)
        else:
            la = rng.uniform(0.5, 1.5)
            lb = -rng.uniform(0, 0.5)
        out.append((s, g, t, float(la), float(lb)))
    return out


def run(method: str, probs, grid=None, report=False):
    """Time solve_tour on each problem; with ``report``, the breakpoint report too (it is
    worked out on first access to ``result.breakpoints``)."""
    times, evals, lengths = [], [], []
    for s, g, t, la, lb in probs:
        t0 = time.perf_counter()
        r = dubtour.solve_tour(s, g, t, 1.0, approach=la, depart=lb, method=method, grid=grid)
        if report:
            r.breakpoints  # noqa: B018 - the access is what is timed
        times.append(time.perf_counter() - t0)
        evals.append(r.evaluations)
        lengths.append(r.length)
    return np.array(times), np.array(evals), np.array(lengths)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", type=int, default=200)
    ap.add_argument("--paper", type=int, default=40, help="problems for the (slow) paper method")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    probs = problems(args.problems, args.seed)
    run("exact", probs[:5])  # warm up imports and caches
    rows = {}
    rows["exact"] = run("exact", probs)
    rows["exact+bps"] = run("exact", probs, report=True)
    rows["grid 10^4"] = run("grid", probs, 10_000)
    rows["paper"] = run("paper", probs[: args.paper])
    s = np.array([p[0] for p in probs])
    g = np.array([p[1] for p in probs])
    t = np.array([p[2] for p in probs])
    la = np.array([p[3] for p in probs])
    lb = np.array([p[4] for p in probs])
    dubtour.solve_tours(s[:2], g[:2], t[:2], 1.0, approach=la[:2], depart=lb[:2])  # warm up
    t0 = time.perf_counter()
    batch = dubtour.solve_tours(s, g, t, 1.0, approach=la, depart=lb, workers=1)
    batch_time = (time.perf_counter() - t0) / len(probs)
    # The same 10^4-heading grid, batched like solve_tours: every problem's grid through the
    # vectorised kernel, 20 problems (2 x 200,000 pairs) a call.
    alpha = np.arange(10_000) * (2 * np.pi / 10_000)
    t0 = time.perf_counter()
    grid_best = []
    for lo in range(0, len(probs), 20):
        for sp, gp, tp, lap, lbp in probs[lo:lo + 20]:
            u = np.stack([np.cos(alpha), np.sin(alpha)], axis=1)
            a = np.concatenate([tp - lap * u, alpha[:, None]], axis=1)
            b = np.concatenate([tp + lbp * u, alpha[:, None]], axis=1)
            total = (dubtour.shortest_length(sp, a, 1.0, workers=1)
                     + dubtour.shortest_length(b, gp, 1.0, workers=1) + lap + lbp)
            grid_best.append(total.min())
    grid_batch_time = (time.perf_counter() - t0) / len(probs)

    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, NumPy {np.__version__}")
    print(f"{len(probs)} problems (paper method on the first {args.paper}), seed {args.seed}\n")
    exact_len = rows["exact"][2]
    print(f"{'method':10s} {'median ms':>10s} {'q1 ms':>8s} {'q3 ms':>8s} {'evals':>7s} "
          f"{'worse than exact':>17s}")
    for name, (times, evals, lengths) in rows.items():
        ref = exact_len[: len(lengths)]
        worse = int(np.sum(lengths > ref + 1e-9))
        better = int(np.sum(lengths < ref - 1e-9))
        print(f"{name:10s} {1e3 * np.median(times):10.3f} {1e3 * np.percentile(times, 25):8.3f} "
              f"{1e3 * np.percentile(times, 75):8.3f} {int(np.median(evals)):7d} "
              f"{worse:>8d} ({better} better)")
    print(f"{'batch':10s} {1e3 * batch_time:10.3f}   (solve_tours on all {len(probs)}, per tour; "
          f"max |length - exact| = {np.max(np.abs(batch['length'] - exact_len)):.1e})")
    print(f"{'grid batch':10s} {1e3 * grid_batch_time:10.3f}   (the 10^4 grid through "
          "shortest_length, per tour; worse than exact on "
          f"{int(np.sum(np.array(grid_best) > exact_len + 1e-9))})")
    ratio = np.median(rows["grid 10^4"][0]) / np.median(rows["exact"][0])
    print(f"\none problem at a time: exact is {ratio:.2f}x the speed of the 10^4-heading grid "
          "(median time ratio, same run)")
    print(f"many problems at once: exact (solve_tours) is {grid_batch_time / batch_time:.2f}x "
          "the speed of the grid through shortest_length")


if __name__ == "__main__":
    main()
