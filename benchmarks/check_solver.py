"""The exact solver's answers did not move: a reference from one build, compared with another.

    python benchmarks/check_solver.py save /tmp/ref.npz      # with the build before a change
    python benchmarks/check_solver.py compare /tmp/ref.npz   # with the build after it

60,000 random problems in six groups: plain (20,000, all words), word subsets, heading windows
(a tenth of them empty), approach / depart variants (zero, la + lb = 0, long approaches),
degenerate ones (positions on a unit lattice, headings multiples of 45 degrees, goal = start,
target on the start or the goal, zero segment) and scales (tiny and large boxes, headings
beyond 100 rad). Each group: the pruned search (solve_many, one thread) gives the heading,
length, kind and evaluation count; the heading and length reported once the breakpoints are
moved off their knife edge (clear_headings), and its evaluations; the best word of each leg at
that heading; and, on its first 300 problems, the full search that keeps its analysis
(solve_one) gives heading, length, kind, evaluations and the numbers of knots and events.
``compare`` counts the problems whose length differs by more than 1e-12 relative, or whose
words, kind or analysis (knots, events) differ ("mismatches"), and, apart, those that are not
the same bits or not the same evaluation count.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from dubtour import _core
from dubtour.tour_exact import TourSet, clear_headings, solve_exact

GROUPS = ("plain", "word subsets", "windows", "approach/depart", "degenerate", "scales")


def problems(seed: int = 2026) -> list[TourSet]:
    rng = np.random.default_rng(seed)
    out = []
    for kind in range(len(GROUPS)):
        n = 20_000 if kind == 0 else 8_000
        start = np.c_[rng.uniform(-5, 5, (n, 2)), rng.uniform(-7, 7, n)]
        goal = np.c_[rng.uniform(-5, 5, (n, 2)), rng.uniform(-7, 7, n)]
        target = rng.uniform(-5, 5, (n, 2))
        r = rng.choice([0.3, 1.0, 2.0, rng.uniform(0.1, 3)], n) if kind != 4 else np.ones(n)
        la = rng.uniform(0, 2, n)
        lb = np.maximum(rng.uniform(-1, 2, n), -la)
        allowed = np.ones((n, 6), bool)
        lo, span = np.zeros(n), np.full(n, 2 * np.pi)
        if kind == 1:
            allowed = rng.random((n, 6)) < 0.5
            allowed[~allowed.any(1), rng.integers(0, 6)] = True
        if kind == 2:
            lo, span = rng.uniform(0, 2 * np.pi, n), rng.uniform(0, 2 * np.pi, n)
            span[rng.random(n) < 0.1] = 0.0
        if kind == 3:
            c = rng.integers(0, 4, n)
            la, lb = np.where(c == 0, 0.0, la), np.where(c == 0, 0.0, lb)
            lb = np.where(c == 1, -la, lb)
            la = np.where(c == 2, rng.uniform(5, 20, n), la)
        if kind == 4:
            c = rng.integers(0, 5, n)
            start, goal, target = np.round(start), np.round(goal), np.round(target)
            start[:, 2] = rng.integers(0, 8, n) * np.pi / 4
            goal[:, 2] = rng.integers(0, 8, n) * np.pi / 4
            goal[c == 0] = start[c == 0]
            target[c == 1] = start[c == 1, :2]
            target[c == 2] = goal[c == 2, :2]
            la = np.where(c == 3, 0.0, np.round(la))
            lb = np.where(c == 3, 0.0, np.maximum(np.round(lb), -la))
            allowed = np.where((c == 4)[:, None], rng.random((n, 6)) < 0.5, True)
            allowed[~allowed.any(1), 0] = True
        if kind == 5:
            scale = rng.choice([0.05, 0.5, 30.0], n)[:, None]
            start[:, :2] *= scale
            goal[:, :2] *= scale
            target *= scale
            start[:, 2] += rng.choice([0, 100.0, -1000.0], n)
        out.append(TourSet.of(start, goal, target, r, la, lb, allowed, lo, span))
    return out


def answers(ts: TourSet) -> dict[str, np.ndarray]:
    alpha, total, at_event, _ = solve_exact(ts, 128, workers=1)
    ok = np.flatnonzero(np.isfinite(alpha))
    w1, w2 = np.full(ts.size, -1), np.full(ts.size, -1)
    if ok.size:
        t1, t2, _, _ = ts.tables(ok, alpha[ok])
        w1[ok] = np.argmin(ts.lengths(ok, t1), 1)
        w2[ok] = np.argmin(ts.lengths(ok, t2), 1)
    keep = np.full((min(300, ts.size), 6), np.nan)
    for i in range(keep.shape[0]):
        a, t, e, n, kal, _, ev = _core.tour_solve_one(ts.problems(), i, 128, True)
        keep[i] = a, t, e, n, len(kal), len(ev)
    evals = ts.evaluations.copy()
    heading, length = clear_headings(ts, alpha, total, at_event, 1)
    return {"alpha": alpha, "total": total, "at_event": at_event, "evals": evals, "w1": w1,
            "w2": w2, "keep": keep, "heading": heading, "length": length,
            "clear_evals": ts.evaluations - evals}


def compare(ref, new) -> int:
    n = mismatches = bits = evals = 0
    worst = 0.0
    for k, name in enumerate(GROUPS):
        a = {key: ref[f"{k}_{key}"] for key in ("alpha", "total", "at_event", "evals", "w1",
                                                "w2", "keep")}
        b = new[k]
        fa, fb = np.isfinite(a["total"]), np.isfinite(b["total"])
        both = fa & fb
        bad = fa != fb
        with np.errstate(invalid="ignore"):  # inf - inf where no tour exists
            rel = np.abs(a["total"] - b["total"]) / np.maximum(1.0, np.abs(a["total"]))
        rel = np.where(both, rel, 0.0)
        bad |= rel > 1e-12
        for key in ("at_event", "w1", "w2"):
            bad |= a[key] != b[key]
        same_keep = (a["keep"] == b["keep"]) | (np.isnan(a["keep"]) & np.isnan(b["keep"]))
        answer = [0, 1, 2, 4, 5]  # the full search's heading, length, kind, knots, events
        bad[: a["keep"].shape[0]] |= ~same_keep[:, answer].all(1)
        moved = both & ((a["total"] != b["total"]) | (a["alpha"] != b["alpha"]))
        counted = a["evals"] != b["evals"]
        counted[: a["keep"].shape[0]] |= ~same_keep[:, 3]  # and its evaluations
        if f"{k}_heading" in ref:  # the reported heading: breakpoints moved off the knife edge
            same = (ref[f"{k}_heading"] == b["heading"]) | (np.isnan(ref[f"{k}_heading"])
                                                            & np.isnan(b["heading"]))
            same &= ref[f"{k}_length"] == b["length"]  # (inf where no tour, in both)
            moved |= ~same
            counted |= ref[f"{k}_clear_evals"] != b["clear_evals"]
        print(f"{name:16s} {a['total'].size:6d} problems: {bad.sum()} mismatches, "
              f"{moved.sum()} not the same bits, {counted.sum()} other evaluation counts, "
              f"max rel. length difference {rel.max(initial=0.0):.1e}")
        n += a["total"].size
        mismatches += int(bad.sum())
        bits += int(moved.sum())
        evals += int(counted.sum())
        worst = max(worst, float(rel.max(initial=0.0)))
    print(f"all {n} problems: {mismatches} mismatches, {bits} not the same bits, {evals} other "
          f"evaluation counts, max rel. length difference {worst:.1e}")
    return 1 if mismatches else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("action", choices=["save", "compare"])
    ap.add_argument("path")
    args = ap.parse_args()
    results = [answers(ts) for ts in problems()]
    if args.action == "save":
        np.savez(args.path, **{f"{k}_{key}": v for k, res in enumerate(results)
                               for key, v in res.items()})
        print(f"saved the answers to {sum(r['total'].size for r in results)} problems in "
              f"{args.path}")
        return 0
    return compare(np.load(args.path), results)


if __name__ == "__main__":
    sys.exit(main())
