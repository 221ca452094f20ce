"""What each of the kernel's speed-ups is worth: the kernel with one of them undone, timed in
the same process, interleaved with the kernel itself.

    python benchmarks/ablate_dubins.py [--n 1000000] [--repeats 9]

Each variant is a fresh copy of dubtour.dubins with one piece swapped back for the plain NumPy
way of writing it; CPU time per pair, best of --repeats, 10^6 "near" and "far" pairs as in
bench_dubins.py. The variants give the same lengths (checked here to 1e-12 (1 + L)).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import importlib.util  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

import dubtour.dubins  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_dubins import DISTRIBUTIONS, RADIUS, pairs  # noqa: E402


def fresh_kernel():
    spec = importlib.util.find_spec("dubtour.dubins")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def libm_sincos(theta, s, c, tmp):
    np.sin(theta, s)
    np.cos(theta, c)


def masked_wrap(x, tmp, out, low=None):
    """The first kernel's mod2pi: x - 2 pi floor(x / 2 pi), snap by a masked store."""
    np.multiply(x, 1.0 / (2 * np.pi), tmp)
    np.floor(tmp, tmp)
    np.multiply(tmp, 2 * np.pi, tmp)
    np.subtract(x, tmp, out)
    out[out >= 2 * np.pi - 1e-10] = 0.0
    if low is not None:
        np.maximum(out, low, out=out)  # the absent-word mark rides on the clamp
    return out


def variants():
    yield "kernel as committed", fresh_kernel()
    k = fresh_kernel()
    k._sincos = libm_sincos
    yield "np.sin / np.cos instead of tan(theta/2)", k
    k = fresh_kernel()
    k._wrap = masked_wrap
    yield "mod2pi with a masked store", k
    k = fresh_kernel()
    k._csc_mixed = _scalar_two(k)
    yield "atan2(+-2, p) with a Python number", k
    k = fresh_kernel()
    for name in ("_0", "_HALF", "_1", "_M1", "_2", "_M2", "_6", "_EIGHTH", "_TAU", "_INV_TAU",
                 "_SNAP", "_TOL", "_HUGE"):
        setattr(k, name, float(getattr(k, name)))
    k._wrap.__defaults__ = (0.0,)
    yield "Python floats instead of 0-d arrays", k
    k = fresh_kernel()
    k._lengths_chunk = _lengths_without_skip(k)
    yield "RLR and LRL on every pair (no skip)", k
    for chunk in (4096, 8192, 32768):
        k = fresh_kernel()
        k.CHUNK = chunk
        yield f"CHUNK = {chunk}", k


def _lengths_without_skip(k):
    """_lengths_chunk with RLR and LRL solved on every pair, absent ones marked NaN."""

    def lengths(w, mask, out):
        out.fill(np.inf)
        k._share(w, mask)
        t, p, q = w.t, w.p, w.q
        for i, sign, solve in k._CSC:
            if mask[i]:
                solve(w, sign)
                np.add(t, p, t)
                np.add(t, q, t)
                np.fmin(out, t, out)
        for i, sign in k._CCC:
            if mask[i]:
                c = k._ccc_cos(w, sign, w.c)
                ab = w.ab_s
                np.negative(w.ab, ab) if sign < 0 else np.copyto(ab, w.ab)
                k._ccc(c, w.u_r if sign > 0 else w.u_l, ab, t, p, q, w.tmp)
                np.add(t, p, t)
                np.add(t, q, t)
                np.abs(c, w.tmp)  # absent where |c| > 1 + EXIST_TOL: add sqrt(-) = NaN
                np.subtract(k._CCC_MAX, w.tmp, w.tmp)
                np.minimum(w.tmp, 0.0, out=w.tmp)
                np.sqrt(w.tmp, w.tmp)
                np.add(t, w.tmp, t)
                np.fmin(out, t, out)

    return lengths


def _scalar_two(k):
    original = k._csc_mixed

    def solve(w, sign):
        w.two = 2.0  # a Python number: atan2's slow (non-SIMD) broadcast path
        return original(w, sign)

    return solve


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeats", type=int, default=9)
    args = ap.parse_args(argv)
    runs = list(variants())
    for name, half_width in DISTRIBUTIONS.items():
        q0, q1 = pairs(args.n, half_width, seed=1 if name == "near" else 2)
        truth = dubtour.dubins.shortest_length(q0, q1, RADIUS)
        best = [float("inf")] * len(runs)
        for _ in range(args.repeats):
            for i, (_label, k) in enumerate(runs):
                t0 = time.process_time()
                k.shortest_length(q0, q1, RADIUS)
                best[i] = min(best[i], time.process_time() - t0)
        print(f"{name} ({args.n} pairs, CPU ns per pair, best of {args.repeats})")
        for (label, k), t in zip(runs, best, strict=True):
            got = k.shortest_length(q0[:100_000], q1[:100_000], RADIUS)
            ref = truth[:100_000]
            fin = np.isfinite(ref)
            same = np.array_equal(np.isfinite(got), fin) and np.all(
                np.abs(got[fin] - ref[fin]) <= 1e-12 * (1 + ref[fin]))
            print(f"  {label:42s} {t / args.n * 1e9:7.1f}" + ("" if same else "  DIFFERS"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
