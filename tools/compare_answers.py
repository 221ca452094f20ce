"""Compare the answer files of tools/portable_check.cpp builds (tools/check_portable.sh).

The first file is the reference. The builds use no fused multiply-add (-ffp-contract=off)
and the same libm algorithms, so they must round alike: the scalar kernel's lengths and the
solver's headings, lengths, kinds of optimum and evaluation counts, and the heading, length and
count reported once a breakpoint is moved off its knife edge, must be the same bits in every
build (the largest relative difference is printed too). Each build's batch driver must be
within 1e-13 (1 + L) of its own scalar kernel (the block kernel's stated bound). Exit status 1
if any check fails.
"""

from __future__ import annotations

import math
import sys


def read(path: str) -> dict[str, list[list[float]]]:
    out: dict[str, list[list[float]]] = {"pair": [], "tour": []}
    with open(path) as f:
        for line in f:
            kind, _, *vals = line.split()
            out[kind].append([float.fromhex(v) if ("x" in v or "n" in v) else float(v)
                              for v in vals])
    return out


def rel(a: float, b: float) -> float:
    if a == b or (math.isnan(a) and math.isnan(b)):
        return 0.0
    return abs(a - b) / max(1.0, abs(a), abs(b))


def main(paths: list[str]) -> int:
    ref = read(paths[0])
    bad = 0
    for path in paths:
        got = read(path)
        name = path.rsplit("/", 1)[-1]
        if len(got["pair"]) != len(ref["pair"]) or len(got["tour"]) != len(ref["tour"]):
            print(f"{name}: another number of answers than {paths[0]}")
            bad += 1
            continue
        pairs = list(zip(got["pair"], ref["pair"], strict=True))
        tours = list(zip(got["tour"], ref["tour"], strict=True))
        own = max(abs(b - s) / (1 + s) for s, b in got["pair"] if math.isfinite(s))
        worst_p = max(rel(g[0], r[0]) for g, r in pairs)
        same_p = sum(g[0] == r[0] for g, r in pairs)
        worst_t = max(max(rel(g[0], r[0]), rel(g[1], r[1])) for g, r in tours)
        same_t = sum(g[:2] == r[:2] for g, r in tours)
        kind = sum(g[2] != r[2] for g, r in tours)
        evals = sum(g[3] != r[3] for g, r in tours)
        # the heading and length reported once a breakpoint is moved off its knife edge, and
        # the headings that took
        cleared = sum(g[4:6] != r[4:6] or g[6] != r[6] for g, r in tours)
        print(f"{name}: pairs {len(pairs)} (scalar vs reference: max rel {worst_p:.1e}, "
              f"{same_p} same bits; batch vs own scalar: max {own:.1e} (1 + L)); "
              f"tours {len(tours)} (max rel {worst_t:.1e}, {same_t} same bits, {kind} other "
              f"kind, {evals} other evaluation count, {cleared} other reported heading, "
              f"length or its count)")
        if same_p < len(pairs) or same_t < len(tours) or kind or evals or cleared or \
                own > 1e-13:
            bad += 1
    print("ok" if not bad else "FAILED")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
