"""The fixed-order chain solver: time and length on issue 12's instances, beside a peer checkout.

    python benchmarks/bench_chain.py [--peer /path/to/other/src] [--repeat 3]

Instances (start, goal, targets, radius):

- ``dense100``: 100 targets 2.5 r apart, each turn of the chain uniform in +-1.5 rad, approach
  and depart in [0, 0.5] r (tests/test_mission_chain.py's ``dense_chain``, seed 0);
- ``random700``: 700 targets uniform in a square of side 20 sqrt(700) r, approach and depart in
  [0, 1] r (benchmarks/bench_mission.py's instance, seed 700);
- ``kaya4``: Kaya's Example 4, ten points between two fixed states, r = 1/3; the length the
  iterative dynamic programme of Frego et al. (RA-L 2020, GitHub icosac/MPDP) gives is
  7.46756219733842652.

Each is solved by ``dubtour.solve_mission`` with its defaults (the time includes the
fixed-order lower bound it reports), the best of ``--repeat`` runs after one warm-up solve.
With ``--peer``, the same instances are solved in a second process by the dubtour found at that
``src`` directory (e.g. a worktree of main built with its own core), in the same run, so the
ratio holds on a loaded machine where the absolute times do not. Single core for NumPy's own
thread pools; the core's programmes and descents use every core, as in use.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

from dubtour import Target, solve_mission  # noqa: E402

KAYA4_PUBLISHED = 7.46756219733842652


def dense_chain(n: int, seed: int = 0, spacing: float = 2.5, r: float = 1.0):
    rng = np.random.default_rng(seed)
    p, h, targets = np.zeros(2), 0.0, []
    for _ in range(n):
        h += rng.uniform(-1.5, 1.5)
        p = p + spacing * r * np.array([np.cos(h), np.sin(h)])
        targets.append(Target(float(p[0]), float(p[1]), approach=float(rng.uniform(0, 0.5)),
                              depart=float(rng.uniform(0, 0.5))))
    return (0.0, 0.0, 0.0), (float(p[0]) + 2.0 * r, float(p[1]), 1.0), targets, r


def random_targets(n: int, seed: int):
    rng = np.random.default_rng(seed)
    side = 10.0 * np.sqrt(n)
    ts = [Target(*rng.uniform(-side, side, 2), approach=float(rng.uniform(0, 1)),
                 depart=float(rng.uniform(0, 1))) for _ in range(n)]
    return (0.0, 0.0, 0.0), (0.0, 0.0, np.pi), ts, 1.0


def kaya4():
    points = [(0.0, 0.5), (0.5, 0.5), (1.0, 0.5), (1.5, 0.5), (2.0, 0.5), (2.0, 0.0),
              (1.5, 0.0), (1.0, 0.0), (0.5, 0.0), (0.0, 0.0)]
    return (0.5, 1.2, 5 * np.pi / 6), (0.0, -0.5, 0.0), [Target(x, y) for x, y in points], 1 / 3


INSTANCES = {"dense100": lambda: dense_chain(100), "random700": lambda: random_targets(700, 700),
             "kaya4": kaya4}


def solve(name: str, repeat: int) -> dict:
    """The best time of ``repeat`` solves of instance ``name`` (after a warm-up), its length
    and lower bound."""
    start, goal, targets, r = INSTANCES[name]()
    solve_mission(*kaya4())  # warm-up: loading the core, first allocations
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = solve_mission(start, goal, targets, r)
        best = min(best, time.perf_counter() - t0)
    return {"seconds": best, "length": res.length, "lower_bound": res.lower_bound}


def peer(src: str, name: str, repeat: int) -> dict:
    env = dict(os.environ, PYTHONPATH=src)
    out = subprocess.run([sys.executable, __file__, "--solve", name, "--repeat", str(repeat)],
                         env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--peer", help="src directory of another dubtour checkout to compare")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--instances", default=",".join(INSTANCES))
    ap.add_argument("--solve", help=argparse.SUPPRESS)  # worker mode: one instance, as JSON
    args = ap.parse_args()
    if args.solve:
        print(json.dumps(solve(args.solve, args.repeat)))
        return
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}, load {os.getloadavg()[0]:.2f}")
    print(f"{'instance':>10s} {'ours s':>8s} {'ours length':>20s} {'gap to bound':>12s} "
          f"{'peer s':>8s} {'peer length':>20s} {'(ours-peer)/peer':>16s}")
    for name in args.instances.split(","):
        ours = solve(name, args.repeat)
        gap = (ours["length"] - ours["lower_bound"]) / ours["length"]
        row = f"{name:>10s} {ours['seconds']:8.3f} {ours['length']:20.12f} {gap:12.2e}"
        if args.peer:
            other = peer(args.peer, name, args.repeat)
            rel = (ours["length"] - other["length"]) / other["length"]
            row += f" {other['seconds']:8.3f} {other['length']:20.12f} {rel:16.2e}"
        print(row)
        if name == "kaya4":
            print(f"{'':>10s} published 7.46756219733842652: (ours - published) / published = "
                  f"{(ours['length'] - KAYA4_PUBLISHED) / KAYA4_PUBLISHED:.2e}")
    print(f"load at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
