"""What the kernel's pruning and its SIMD blocks are worth, timed in the same process.

    python benchmarks/ablate_dubins.py [--n 1000000] [--repeats 7]

Variants (the compiled core, one thread, CPU ns per pair, best of --repeats, 10^6 "near" and
"far" pairs as in bench_dubins.py):
  - every word: the scalar kernel's full table of each pair (``_core.tables``, every word
    solved) and the minimum of its six sums, the way the kernel worked before the pruning;
  - pruned: the scalar kernel's shortest length (``_core.shortest(simd="scalar")``: lower
    bounds, the word of least bound solved first, stop when no bound is below the best);
  - SIMD: the block kernel at the level this CPU runs (``_core.simd_level()``), every word
    of a register of pairs without branches, flagged lanes redone by the scalar kernel.
Every word and pruned give the same lengths (checked here bit for bit); SIMD is checked to
1e-12 (1 + L).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from dubtour import _core

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_dubins import DISTRIBUTIONS, RADIUS, pairs  # noqa: E402


def every_word(q0, q1, r, allowed, out):
    n = q0.shape[0]
    tab = np.empty((n, 6, 3))
    _core.tables(q0, q1, r, allowed, tab, np.empty((n, 6)))
    total = tab.sum(axis=2)
    np.min(np.where(np.isnan(total), np.inf, total), axis=1, out=out)
    out *= r


def pruned(q0, q1, r, allowed, out):
    _core.shortest(q0, q1, r, allowed, out, 1, "scalar")


def simd(q0, q1, r, allowed, out):
    _core.shortest(q0, q1, r, allowed, out, 1, _core.simd_level())


VARIANTS = (("every word (table + min)", every_word), ("pruned (scalar)", pruned),
            (f"SIMD ({_core.simd_level()})", simd))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args(argv)
    allowed = np.ones(6, dtype=np.bool_)
    ok = True
    for name, half_width in DISTRIBUTIONS.items():
        q0, q1 = pairs(args.n, half_width, seed=1 if name == "near" else 2)
        r = np.full(args.n, RADIUS)
        outs = [np.empty(args.n) for _ in VARIANTS]
        best = [float("inf")] * len(VARIANTS)
        for _ in range(args.repeats):
            for i, (_label, fn) in enumerate(VARIANTS):
                t0 = time.process_time()
                fn(q0, q1, r, allowed, outs[i])
                best[i] = min(best[i], time.process_time() - t0)
        same = np.array_equal(outs[0], outs[1])
        fin = np.isfinite(outs[1])
        close = bool(np.array_equal(fin, np.isfinite(outs[2])) and np.all(
            np.abs(outs[2][fin] - outs[1][fin]) <= 1e-12 * (1 + outs[1][fin])))
        ok &= same and close
        print(f"{name} ({args.n} pairs, CPU ns per pair, best of {args.repeats}); every word and "
              f"pruned bit-identical: {same}; SIMD within 1e-12 (1 + L): {close}")
        for (label, _fn), t in zip(VARIANTS, best, strict=True):
            print(f"  {label:28s} {t / args.n * 1e9:7.1f}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
