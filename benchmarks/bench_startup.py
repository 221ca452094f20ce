"""Wall time of starting dubtour: ``import dubtour`` and one ``dubtour path`` command.

    python benchmarks/bench_startup.py [--runs 15] [--old-python PY --old-path SRC]

Each command runs ``--runs`` times as a fresh process (after one untimed run, so the file cache
is warm); the median and the quartiles are reported, beside ``python -c pass`` and
``python -c "import numpy"`` measured in the same run, as the floor any Python program pays.
With ``--old-python`` and ``--old-path``, the same commands also run on another interpreter
with ``PYTHONPATH=SRC`` (e.g. the Numba-based tree before the native core), interleaved with
this one so that both see the same machine.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numpy as np
from _common import cpu_model

PATH_ARGS = ["path", "--start", "0,0,90", "--goal", "4,0,-90", "--radius", "1"]
CLI = "import sys; from dubtour.cli import main; sys.argv = ['dubtour'] + sys.argv[1:]; main()"


def commands(python: str) -> dict[str, list[str]]:
    return {
        "python -c pass": [python, "-c", "pass"],
        "import numpy": [python, "-c", "import numpy"],
        "import dubtour": [python, "-c", "import dubtour"],
        "dubtour path": [python, "-c", CLI, *PATH_ARGS],
    }


def timed(cmd: list[str], env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=15)
    ap.add_argument("--old-python", help="interpreter of the tree to compare with")
    ap.add_argument("--old-path", help="PYTHONPATH of the tree to compare with")
    args = ap.parse_args()
    sides = {"now": (sys.executable, dict(os.environ))}
    if args.old_python:
        env = dict(os.environ, PYTHONPATH=args.old_path or "")
        sides["old"] = (args.old_python, env)
    times: dict[tuple[str, str], list[float]] = {}
    for side, (python, env) in sides.items():
        for name, cmd in commands(python).items():
            timed(cmd, env)  # warm the file cache (and, for the old tree, Numba's cache)
            times[(side, name)] = []
    for _ in range(args.runs):
        for side, (python, env) in sides.items():
            for name, cmd in commands(python).items():
                times[(side, name)].append(timed(cmd, env))
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}, "
          f"{args.runs} runs each")
    print(f"{'side':5s} {'command':16s} {'median s':>9s} {'q1 s':>7s} {'q3 s':>7s}")
    for (side, name), t in times.items():
        print(f"{side:5s} {name:16s} {np.median(t):9.3f} {np.percentile(t, 25):7.3f} "
              f"{np.percentile(t, 75):7.3f}")
    if "old" in sides:
        for name in ("import dubtour", "dubtour path"):
            ratio = np.median(times[("old", name)]) / np.median(times[("now", name)])
            print(f"{name}: {ratio:.1f}x faster than the old tree (median ratio, same run)")


if __name__ == "__main__":
    main()
