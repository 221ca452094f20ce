"""The exact touring solver's own speed, beside a peer checkout's, alternating in one run.

    python benchmarks/bench_solver.py --peer /path/to/other/src [--problems 20000] [--rounds 3]

``dubtour.solve_tours`` on ``bench_batch.py``'s problem mix (seed 0), one thread
(``workers=1``) and then both cores (``workers=2``): the process time a problem (best of three
calls in a process) and the tours a second of wall time. Each round runs this checkout and the
peer in turn, each in its own process (its src directory first on the path), so that both see
the same drift of the shared machine; the ratio of the two is the figure to quote. Without
--peer only this checkout runs.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.join(os.path.dirname(HERE), "src")


def measure(n: int, workers: int) -> dict:
    """In this process: best process time a problem and wall rate of three solve_tours calls."""
    sys.path.insert(0, HERE)
    from bench_batch import problems

    import dubtour

    p = problems(n, 0)
    kw = dict(start=np.c_[p["start_x"], p["start_y"], p["start_heading"]],
              goal=np.c_[p["goal_x"], p["goal_y"], p["goal_heading"]],
              target=np.c_[p["target_x"], p["target_y"]], radius=1.0,
              approach=p["approach"], depart=p["depart"], workers=workers)
    cpu, wall = [], []
    for _ in range(3):
        t0, w0 = time.process_time(), time.perf_counter()
        dubtour.solve_tours(**kw)
        cpu.append(time.process_time() - t0)
        wall.append(time.perf_counter() - w0)
    return {"us_per_problem": min(cpu) / n * 1e6, "tours_per_s": n / min(wall),
            "dubtour": os.path.dirname(dubtour.__file__)}


def run(src: str, n: int, workers: int) -> dict:
    """measure() in a new process with ``src`` first on the path."""
    code = f"import bench_solver, json; print(json.dumps(bench_solver.measure({n}, {workers})))"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([src, HERE]))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--peer", help="src directory of another dubtour checkout (core built)")
    ap.add_argument("--problems", type=int, default=20_000)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    print(f"load average {os.getloadavg()}", flush=True)
    for workers in (1, 2):
        ours, theirs = [], []
        for _ in range(args.rounds):
            ours.append(run(SRC, args.problems, workers))
            if args.peer:
                theirs.append(run(args.peer, args.problems, workers))
        best = min(r["us_per_problem"] for r in ours)
        rate = max(r["tours_per_s"] for r in ours)
        line = f"workers={workers}: {best:.1f} us a problem (process), {rate:,.0f} tours/s"
        if theirs:
            pb = min(r["us_per_problem"] for r in theirs)
            pr = max(r["tours_per_s"] for r in theirs)
            line += (f"; peer {pb:.1f} us, {pr:,.0f} tours/s; speed-up {pb / best:.3f}x "
                     f"(process), {rate / pr:.3f}x (wall)")
        print(line, flush=True)
    print(f"load average {os.getloadavg()}", flush=True)


if __name__ == "__main__":
    main()
