"""Checks behind the kernel's speed-ups: the pruning is exact, and the answers did not move.

    python benchmarks/check_kernel.py            # 10^6 random pairs of each distribution
    python benchmarks/check_kernel.py --n 100000

1. Pruning. ``shortest_length`` (``kernel.shortest``) solves only the words whose lower bound
   is below the best length found so far. Here every word is solved (``segment_table``, the
   kernel's full table) and the minimum taken, and the results must be bit for bit the same,
   for every word selection: on random pairs ("near": positions in [-3r, 3r]^2, "far":
   [-50r, 50r]^2) and on adversarial pairs built on the existence boundaries.
2. Against the kernel before the speed work (git 5071f33, the first commit): every word
   selection, lengths and segment tables, on the same pairs. The compiled kernel works in the
   world frame (no atan2 for the direction to the goal), so results differ in the last bits;
   they must agree to 1e-12 (1 + L) on random pairs. On adversarial pairs (tangent or
   coincident circles, the existence and wrap boundaries, start == goal) a last-bit change
   can move a result by sqrt(eps) or flip a word across its tolerance; those pairs are
   counted, and OMPL says which kernel is nearer the truth.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
import tempfile

import numpy as np
from _common import random_pairs

import dubtour

SELECTIONS = ["all", "csc", "ccc", "LSL", "RSR", "LSR", "RSL", "RLR", "LRL",
              "LSL,LRL", "RSR,RLR", "LSR,RSL", "LSR,RLR", "RSL,LRL", "LSL,RSR,RLR"]
TWO_PI = 2 * np.pi
RADIUS = 1.7


def unpruned_lengths(q0, q1, radius, words="all"):
    """shortest_length with every allowed word solved: the minimum of the full table."""
    total = dubtour.segment_table(q0, q1, radius, words).sum(axis=-1)
    total[np.isnan(total)] = np.inf
    return total.min(axis=-1) * radius


def adversarial_pairs(seed=3):
    """Pairs on the boundaries where a word appears, a turn wraps, or the geometry degenerates."""
    rng = np.random.default_rng(seed)
    r = RADIUS
    eps = np.array([-1e-8, -1e-10, -1e-11, -1e-12, -1e-14, 0.0, 1e-14, 1e-12, 1e-11, 1e-10,
                    1e-8])
    m = 4000
    starts = np.column_stack([rng.uniform(-5, 5, m), rng.uniform(-5, 5, m),
                              rng.uniform(-np.pi, np.pi, m)])
    h1 = rng.uniform(-np.pi, np.pi, m)
    bearing = rng.uniform(-np.pi, np.pi, m)
    e = rng.choice(eps, m)
    out0, out1, kinds = [], [], []

    def centre(q, k):  # turning centre of sense k (+1 left, -1 right)
        return q[:, :2] + k * r * np.column_stack([-np.sin(q[:, 2]), np.cos(q[:, 2])])

    def add(q0, q1, kind):
        out0.append(q0)
        out1.append(q1)
        kinds.extend([kind] * len(q0))

    # end circles 4 r (1 + e) apart: RLR (right, right) and LRL (left, left) appear
    for k0, k1, kind in ((-1, -1, "RLR boundary"), (1, 1, "LRL boundary"),
                         (1, -1, "LSR boundary"), (-1, 1, "RSL boundary")):
        gap = (4.0 if k0 == k1 else 2.0) * r * (1 + e)
        c1 = centre(starts, k0) + gap[:, None] * np.column_stack([np.cos(bearing),
                                                                  np.sin(bearing)])
        goal_xy = c1 - k1 * r * np.column_stack([-np.sin(h1), np.cos(h1)])
        add(starts, np.column_stack([goal_xy, h1]), kind)
    # start == goal, and goals 1e-12 r away or on a turning circle of the start
    add(starts, starts.copy(), "start == goal")
    tiny = starts + np.column_stack([1e-12 * r * np.cos(bearing), 1e-12 * r * np.sin(bearing),
                                     rng.uniform(-np.pi, np.pi, m)])
    add(starts, tiny, "goal 1e-12 r away")
    arc = rng.uniform(0, TWO_PI, m)
    k = rng.choice([1.0, -1.0], m)
    c0 = centre(starts, k[:, None])
    h = starts[:, 2] + k * arc
    on = c0 + k[:, None] * r * np.column_stack([np.sin(h), -np.cos(h)])
    add(starts, np.column_stack([on, h]), "goal on a turning circle")
    # straight ahead (t = q = 0, right at the wrap) and headings at +-pi, far from [0, 2 pi)
    ahead = starts + np.column_stack([3 * r * np.cos(starts[:, 2]),
                                      3 * r * np.sin(starts[:, 2]), np.zeros(m)])
    add(starts, ahead, "straight ahead")
    s = starts.copy()
    s[:, 2] = rng.choice([np.pi, -np.pi, 1e3, -1e3, 0.0], m)
    g = starts[rng.permutation(m)]
    g[:, 2] = rng.choice([np.pi, -np.pi, 1e3, -1e3, 0.0], m)
    add(s, g, "headings +-pi, +-1e3")
    far = starts + np.column_stack([1e7 * r * np.cos(bearing), 1e7 * r * np.sin(bearing),
                                    np.zeros(m)])
    add(starts, far, "1e7 r apart")
    return np.concatenate(out0), np.concatenate(out1), np.array(kinds)


def old_kernel(commit: str = "5071f33"):
    """dubins.py of git ``commit`` (by default 5071f33, the first kernel), loaded as a module
    (None outside a git checkout)."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    try:
        text = subprocess.run(["git", "-C", root, "show", f"{commit}:src/dubtour/dubins.py"],
                              capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    text = text.replace("from .", "from dubtour.")
    with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as fh:
        fh.write(text)
    spec = importlib.util.spec_from_file_location(f"dubtour_{commit}", fh.name)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    os.unlink(fh.name)
    return module


def same_bits(x, y):
    return np.array_equal(x, y, equal_nan=True)


def check_pruning(sets) -> bool:
    ok = True
    for name, (q0, q1, _kinds) in sets.items():
        bad = [words for words in SELECTIONS
               if not same_bits(dubtour.shortest_length(q0, q1, RADIUS, words),
                                unpruned_lengths(q0, q1, RADIUS, words))]
        print(f"pruning, {name:11s} {len(q0):8d} pairs: "
              + ("bit-identical to the full table's minimum for all selections" if not bad
                 else f"DIFFER: {bad}"))
        ok &= not bad
    return ok


def compare_old(sets, old) -> bool:
    ok = True
    space = None
    try:
        from ompl import base as ob

        space = ob.DubinsStateSpace(RADIUS, False)
        s0, s1 = space.allocState(), space.allocState()  # never freed (crashes 2.0.1)
    except ImportError:
        pass

    def ompl(a, b):
        out = []
        for (x0, y0, h0), (x1, y1, h1) in zip(a.tolist(), b.tolist(), strict=True):
            s0.setX(x0), s0.setY(y0), s0.setYaw(h0), s1.setX(x1), s1.setY(y1), s1.setYaw(h1)
            out.append(space.distance(s0, s1))
        return np.array(out)

    for name, (q0, q1, kinds) in sets.items():
        worst, n_flip = 0.0, 0
        differs = np.zeros(len(q0), dtype=bool)  # by more than 1e-12 (1 + L), any selection
        gap_any = np.zeros(len(q0))
        for words in SELECTIONS:
            new = dubtour.shortest_length(q0, q1, RADIUS, words)
            ref = old.shortest_length(q0, q1, RADIUS, words)
            flip = np.isinf(new) != np.isinf(ref)
            both = np.isfinite(new) & np.isfinite(ref)
            err = np.zeros_like(new)
            err[both] = np.abs(new[both] - ref[both]) / (1 + ref[both])
            worst = max(worst, float(err.max()))
            n_flip += int(flip.sum())
            differs |= (err > 1e-12) | flip
            gap_any = np.maximum(gap_any, err)
        k = min(len(q0), 200_000)
        tn = dubtour.segment_table(q0[:k], q1[:k], RADIUS)
        to = old.segment_table(q0[:k], q1[:k], RADIUS)
        nan_flip = int((np.isnan(tn[..., 0]) != np.isnan(to[..., 0])).sum())
        both = ~np.isnan(tn) & ~np.isnan(to)
        gap = np.abs(tn - to)
        gap = np.minimum(gap, np.abs(TWO_PI - gap))  # a turn of 2 pi - 1e-11 is one of ~0
        table_worst = float(gap[both].max()) if both.any() else 0.0
        print(f"vs 5071f33, {name:11s} {len(q0):8d} pairs, {len(SELECTIONS)} selections: "
              f"max |dL| / (1 + L) = {worst:.1e}, {int(differs.sum())} pairs over 1e-12, "
              f"{n_flip} inf/finite flips; table (words 'all') max {table_worst:.1e}, "
              f"{nan_flip} NaN flips")
        if kinds is None:
            ok &= not differs.any() and n_flip == 0
            continue
        new = dubtour.shortest_length(q0, q1, RADIUS)
        ref = old.shortest_length(q0, q1, RADIUS)
        truth = ompl(q0, q1) if space is not None else None
        for kind in np.unique(kinds):
            sel = kinds == kind
            line = (f"    {kind:26s} {int(differs[sel].sum()):5d} of {int(sel.sum())} differ "
                    f"(max {gap_any[sel].max():.1e})")
            if truth is not None:
                d_new = np.abs(new[sel] - truth[sel]) / (1 + truth[sel])
                d_old = np.abs(ref[sel] - truth[sel]) / (1 + truth[sel])
                line += (f"; words 'all' off OMPL by > 1e-9: new {int((d_new > 1e-9).sum())},"
                         f" old {int((d_old > 1e-9).sum())}")
            print(line)
    return ok


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    args = ap.parse_args(argv)
    sets = {}
    for name, half_width, seed in (("near", 3.0, 11), ("far", 50.0, 12)):
        q0, q1 = random_pairs(args.n, half_width, seed, RADIUS)
        sets[name] = (q0, q1, None)
    sets["adversarial"] = adversarial_pairs()
    ok = check_pruning(sets)
    old = old_kernel()
    if old is None:
        print("git 5071f33 not available: comparison with the old kernel skipped")
    else:
        ok &= compare_old(sets, old)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
