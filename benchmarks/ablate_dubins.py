"""What the compiled kernel's pruning is worth: ``kernel.shortest`` against the same kernel
solving every word, timed in the same process, interleaved.

    python benchmarks/ablate_dubins.py [--n 1000000] [--repeats 7]

Variants (all compiled, one core, CPU ns per pair, best of --repeats, 10^6 "near" and "far"
pairs as in bench_dubins.py):
  - pruned: ``kernel.shortest`` as committed (lower bounds, the word of least bound solved
    first, stop when no bound is below the best);
  - every word: ``kernel.pair_table`` of each pair and the minimum of its six sums, the way
    the kernel worked before the pruning;
  - frame only: the frame and the existence quantities, no word solved (a floor: what every
    variant pays before its first atan2).
The variants give the same lengths (checked here bit for bit).

The NumPy kernel's own speed-ups (sin and cos through tan(theta/2), work arrays, chunk
size, ...) were measured by the earlier version of this script; that kernel is gone (see
docs/benchmarks.md), so they are not repeated.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402

from dubtour import kernel  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_dubins import DISTRIBUTIONS, RADIUS, pairs  # noqa: E402


@njit(cache=True)
def every_word(q0, q1, r, allowed, out):
    flags = kernel.as_flags(allowed)
    for i in range(q0.shape[0]):
        h0, h1 = q0[i, 2], q1[i, 2]
        tab, _ = kernel.pair_words_sc(q0[i, 0], q0[i, 1], h0, math.cos(h0), math.sin(h0),
                                      q1[i, 0], q1[i, 1], h1, math.cos(h1), math.sin(h1), r[i],
                                      flags)
        best = math.inf
        for w in range(6):
            s = tab[3 * w] + tab[3 * w + 1] + tab[3 * w + 2]
            if s < best:
                best = s
        out[i] = best * r[i]


@njit(cache=True)
def frame_only(q0, q1, r, allowed, out):
    for i in range(q0.shape[0]):
        h0, h1 = q0[i, 2], q1[i, 2]
        d, ux, uy, ca, sa, cb, sb = kernel._frame(q0[i, 0], q0[i, 1], math.cos(h0),
                                                  math.sin(h0), q1[i, 0], q1[i, 1],
                                                  math.cos(h1), math.sin(h1), r[i])
        a, b, c, e = kernel._exist(d, ca, sa, cb, sb)
        out[i] = a + b + c + e + ux + uy


VARIANTS = (("pruned (kernel.shortest)", kernel.shortest), ("every word", every_word),
            ("frame only (no word)", frame_only))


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
        for (_label, fn), out in zip(VARIANTS, outs, strict=True):
            fn(q0[:100], q1[:100], r[:100], allowed, out[:100])  # compile / load the cache
        best = [float("inf")] * len(VARIANTS)
        for _ in range(args.repeats):
            for i, (_label, fn) in enumerate(VARIANTS):
                t0 = time.process_time()
                fn(q0, q1, r, allowed, outs[i])
                best[i] = min(best[i], time.process_time() - t0)
        same = np.array_equal(outs[0], outs[1])
        ok &= same
        print(f"{name} ({args.n} pairs, CPU ns per pair, best of {args.repeats}); pruned and "
              f"every word bit-identical: {same}")
        for (label, _fn), t in zip(VARIANTS, best, strict=True):
            print(f"  {label:28s} {t / args.n * 1e9:7.1f}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
