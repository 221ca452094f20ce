"""Speed of the batch shortest-length kernel, beside OMPL and a plain NumPy version, in one run.

    python benchmarks/bench_dubins.py                  # 10^6 pairs; memory at 10^6 and 10^7
    python benchmarks/bench_dubins.py --quick          # 10^5 pairs, fewer repeats, no 10^7
    python benchmarks/bench_dubins.py --json out.json  # also write every number

One core: the thread pools of NumPy's BLAS are set to one thread before NumPy is imported (the
kernel uses none, but a benchmark should not depend on that), and nothing here is parallel.
The kernel is compiled ahead of time (the C++ core); every timing below is taken after a
warm-up call, except in the cold-start row, which is a fresh process by design.
The machine this runs on is shared and noisy, so every timing is the best of several repeats,
both as CPU time of this process (what the code costs: time spent waiting for the CPU is not
counted) and as wall time. Ratios use the CPU times of the same run.

Pairs: radius r = 2.5; positions uniform in [-3r, 3r]^2 ("near": CCC words exist for about
two thirds of the pairs and win 16% of them) and in [-50r, 50r]^2 ("far": CSC words almost
always); headings uniform in [-pi, pi).

Measured:
  a. dubtour.shortest_length (the compiled kernel, kernel.shortest) on --n pairs, ns per pair;
  a'. the compiled core's batch driver, _core.shortest, at every SIMD level this CPU runs
     (scalar: the reference kernel for every pair; baseline SSE2, avx2, avx512: the block
     kernel, with the scalar kernel for flagged lanes and the tail) on one thread, and at the
     default level on two threads (wall time: CPU time would add up both threads), each as a
     ratio to the plain NumPy version (c) in the same run; and how many pairs the block kernel
     handed to the scalar one;
  b. OMPL's DubinsStateSpace.distance called from Python on --ompl-n pairs, two states allocated
     once and reused (setXY and setYaw of both, then distance; the pairs are Python floats
     made beforehand); the loop with the setters only is timed too, and the distance call
     alone is the difference;
  c. a plain all-words NumPy version written here (`plain_numpy_lengths`): the six closed forms
     of Shkel & Lumelsky / Walker over the whole arrays, np.mod, np.hypot, np.where, no chunks;
     and the same function on chunks of 16k pairs, which is how SPEC section 5 measured it;
  d. one dubtour.shortest_length call on one pair, in microseconds;
  (and, when run from a checkout, the NumPy kernel this one replaced, git 6bc4556, and the
  first kernel, git 5071f33, before any speed work);
  e. cold start: `dubtour path ...` and `python -c "import dubtour"` in a fresh process, best
     of 5 wall times;
  f. peak memory of shortest_length (and of the plain version) beyond its input and output
     arrays, from tracemalloc, in a fresh process for each size.
The kernel's answers are checked against OMPL to 1e-9 (1 + L) on a sample of the same pairs,
and every SIMD level against the scalar kernel on all of them.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from _common import cpu_model, random_pairs  # noqa: E402

import dubtour  # noqa: E402
from dubtour import _core as core  # noqa: E402

ALL_WORDS = np.ones(6, dtype=bool)

RADIUS = 2.5
TWO_PI = 2.0 * np.pi
DISTRIBUTIONS = {"near": 3.0, "far": 50.0}  # half-width of the position box, in radii


def pairs(n: int, half_width: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """n random (start, goal) pairs, shape (n, 3) each."""
    return random_pairs(n, half_width, seed, RADIUS)


def plain_numpy_lengths(q0: np.ndarray, q1: np.ndarray, radius: float) -> np.ndarray:
    """Shortest Dubins length, the straightforward way: all six words over the whole arrays.

    Walker's formulas (dubins.c), as most NumPy ports write them; this is the baseline, not
    dubtour's kernel.
    """
    dx = q1[:, 0] - q0[:, 0]
    dy = q1[:, 1] - q0[:, 1]
    d = np.hypot(dx, dy) / radius
    theta = np.arctan2(dy, dx)
    a = np.mod(q0[:, 2] - theta, TWO_PI)
    b = np.mod(q1[:, 2] - theta, TWO_PI)
    sa, ca, sb, cb = np.sin(a), np.cos(a), np.sin(b), np.cos(b)
    cab = np.cos(a - b)
    d2 = d * d
    lengths = []
    # LSL
    p2 = 2 + d2 - 2 * cab + 2 * d * (sa - sb)
    tmp = np.arctan2(cb - ca, d + sa - sb)
    lengths.append(np.mod(tmp - a, TWO_PI) + np.sqrt(np.maximum(p2, 0)) + np.mod(b - tmp, TWO_PI))
    # RSR
    p2 = 2 + d2 - 2 * cab + 2 * d * (sb - sa)
    tmp = np.arctan2(ca - cb, d - sa + sb)
    lengths.append(np.mod(a - tmp, TWO_PI) + np.sqrt(np.maximum(p2, 0)) + np.mod(tmp - b, TWO_PI))
    # LSR
    p2 = -2 + d2 + 2 * cab + 2 * d * (sa + sb)
    p = np.sqrt(np.maximum(p2, 0))
    tmp = np.arctan2(-ca - cb, d + sa + sb) - np.arctan2(-2.0, p)
    length = np.mod(tmp - a, TWO_PI) + p + np.mod(tmp - b, TWO_PI)
    lengths.append(np.where(p2 >= 0, length, np.inf))
    # RSL
    p2 = -2 + d2 + 2 * cab - 2 * d * (sa + sb)
    p = np.sqrt(np.maximum(p2, 0))
    tmp = np.arctan2(ca + cb, d - sa - sb) - np.arctan2(2.0, p)
    length = np.mod(a - tmp, TWO_PI) + p + np.mod(b - tmp, TWO_PI)
    lengths.append(np.where(p2 >= 0, length, np.inf))
    # RLR
    c = (6 - d2 + 2 * cab + 2 * d * (sa - sb)) / 8
    phi = np.arctan2(ca - cb, d - sa + sb)
    p = np.mod(TWO_PI - np.arccos(np.clip(c, -1, 1)), TWO_PI)
    t = np.mod(a - phi + p / 2, TWO_PI)
    length = t + p + np.mod(a - b - t + p, TWO_PI)
    lengths.append(np.where(np.abs(c) <= 1, length, np.inf))
    # LRL
    c = (6 - d2 + 2 * cab + 2 * d * (sb - sa)) / 8
    phi = np.arctan2(ca - cb, d + sa - sb)
    p = np.mod(TWO_PI - np.arccos(np.clip(c, -1, 1)), TWO_PI)
    t = np.mod(-a - phi + p / 2, TWO_PI)
    length = t + p + np.mod(b - a - t + p, TWO_PI)
    lengths.append(np.where(np.abs(c) <= 1, length, np.inf))
    return radius * np.minimum.reduce(lengths)


def plain_numpy_chunked(q0: np.ndarray, q1: np.ndarray, radius: float,
                        chunk: int = 16384) -> np.ndarray:
    """:func:`plain_numpy_lengths` on chunks of 16k pairs (SPEC section 5's "plain NumPy")."""
    out = np.empty(q0.shape[0])
    for lo in range(0, q0.shape[0], chunk):
        out[lo:lo + chunk] = plain_numpy_lengths(q0[lo:lo + chunk], q1[lo:lo + chunk], radius)
    return out


def best_of(fn, repeats: int) -> tuple[float, float]:
    """(best CPU seconds, best wall seconds) of ``repeats`` calls of ``fn``."""
    cpu = wall = float("inf")
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        c1, w1 = time.process_time(), time.perf_counter()
        cpu, wall = min(cpu, c1 - c0), min(wall, w1 - w0)
    return cpu, wall


def ompl_space():
    try:
        from ompl import base as ob
    except ImportError:
        return None
    return ob.DubinsStateSpace(RADIUS, False)


def ompl_rows(q0: np.ndarray, q1: np.ndarray) -> list:
    """Pairs as Python floats, made before the timing (converting is not OMPL's cost)."""
    return np.hstack([q0, q1]).tolist()


def ompl_lengths(space, rows: list, setters_only: bool = False) -> list:
    """OMPL distance for each pair of ``rows``, two states allocated once and reused (never
    freed: freeState on allocState states crashes the 2.0.1 bindings)."""
    s0, s1 = space.allocState(), space.allocState()
    xy0, h0, xy1, h1 = s0.setXY, s0.setYaw, s1.setXY, s1.setYaw
    distance = space.distance
    if setters_only:
        for x0, y0, a0, x1, y1, a1 in rows:
            xy0(x0, y0), h0(a0), xy1(x1, y1), h1(a1)
        return []
    out = []
    for x0, y0, a0, x1, y1, a1 in rows:
        xy0(x0, y0), h0(a0), xy1(x1, y1), h1(a1)
        out.append(distance(s0, s1))
    return out


MEMORY_PROBE = r"""
import json, sys, tracemalloc
import numpy as np
sys.path.insert(0, {here!r})
from bench_dubins import RADIUS, pairs, plain_numpy_lengths
import dubtour
n, which = int(sys.argv[1]), sys.argv[2]
q0, q1 = pairs(n, 3.0, 7)
fn = dubtour.shortest_length if which == "dubtour" else plain_numpy_lengths
fn(q0[:100], q1[:100], RADIUS)  # imports and first-call caches outside the measurement
tracemalloc.start()
base = tracemalloc.get_traced_memory()[0]
out = fn(q0, q1, RADIUS)
peak = tracemalloc.get_traced_memory()[1]
print(json.dumps({{"extra_bytes": peak - base - out.nbytes, "output_bytes": out.nbytes,
                  "input_bytes": q0.nbytes + q1.nbytes}}))
"""


def peak_memory(n: int, which: str) -> dict:
    here = os.path.dirname(os.path.abspath(__file__))
    code = MEMORY_PROBE.format(here=here)
    done = subprocess.run([sys.executable, "-c", code, str(n), which], capture_output=True,
                          text=True, check=True)
    return json.loads(done.stdout)


def cold_start(repeats: int = 5) -> dict:
    exe = shutil.which("dubtour", path=os.path.dirname(sys.executable)) or shutil.which("dubtour")
    path_cmd = ([exe] if exe else [sys.executable, "-m", "dubtour.cli"]) + [
        "path", "--start", "0,0,90", "--goal", "4,0,-90", "--radius", "1"]
    out = {}
    for name, cmd in (("dubtour path", path_cmd),
                      ("python -c 'import dubtour'", [sys.executable, "-c", "import dubtour"])):
        best = float("inf")
        for _ in range(repeats):
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True)
            best = min(best, time.perf_counter() - t0)
        out[name] = best
    return out


def scalar_call_us(fn, repeats: int) -> float:
    q0, q1 = (0.3, -1.2, 0.4), (2.0, 1.5, -2.1)
    loops = 2000
    cpu, _ = best_of(lambda: [fn(q0, q1, RADIUS) for _ in range(loops)], repeats)
    return cpu / loops * 1e6


def machine() -> dict:
    model = cpu_model()
    return {"cpu": model, "cores": os.cpu_count(), "python": platform.python_version(),
            "numpy": np.__version__,
            "dubtour": getattr(dubtour, "__version__", None), "simd": core.simd_level(),
            "simd_levels": core.simd_levels(), "load_average": os.getloadavg()}


def core_shortest(q0, q1, simd: str, workers: int = 1, out=None) -> np.ndarray:
    out = np.empty(q0.shape[0]) if out is None else out
    core.shortest(q0, q1, np.array([RADIUS]), ALL_WORDS, out, workers, simd)
    return out


def measure_core(q0: np.ndarray, q1: np.ndarray, args, row: dict) -> None:
    """_core.shortest at every SIMD level on one thread, and the default on two (wall)."""
    n = q0.shape[0]
    out = np.empty(n)
    ref = core_shortest(q0, q1, "scalar")
    row["core"] = {}
    for simd in core.simd_levels():
        core_shortest(q0[:1000], q1[:1000], simd)
        cpu, wall = best_of(lambda s=simd: core_shortest(q0, q1, s, 1, out), args.repeats)
        got = core_shortest(q0, q1, simd)
        redone = np.zeros(n, dtype=np.uint8)
        if simd != "scalar":
            core.shortest_redone(q0, q1, np.array([RADIUS]), ALL_WORDS, np.empty(n), redone,
                                 simd)
        row["core"][simd] = {"ns": (cpu / n * 1e9, wall / n * 1e9),
                             "max_rel_vs_scalar": float(np.max(np.abs(got - ref) / (1 + ref))),
                             "redone": float(redone.mean())}
    level = core.simd_level()
    cpu, wall = best_of(lambda: core_shortest(q0, q1, level, 2, out), args.repeats)
    row["core"][f"{level} x2"] = {"ns": (cpu / n * 1e9, wall / n * 1e9), "threads": 2}


def measure(q0: np.ndarray, q1: np.ndarray, args, space, old, numpy_kernel) -> dict:
    """Timings (ns per pair: CPU, wall) of the three implementations and the OMPL check."""
    n = q0.shape[0]
    row: dict = {}
    if dubtour is not None:
        dubtour.shortest_length(q0[:1000], q1[:1000], RADIUS)  # warm up
        cpu, wall = best_of(lambda: dubtour.shortest_length(q0, q1, RADIUS, workers=1),
                            args.repeats)
        row["dubtour"] = (cpu / n * 1e9, wall / n * 1e9)
    measure_core(q0, q1, args, row)
    cpu, wall = best_of(lambda: plain_numpy_lengths(q0, q1, RADIUS), max(3, args.repeats // 2))
    row["plain_numpy"] = (cpu / n * 1e9, wall / n * 1e9)
    cpu, wall = best_of(lambda: plain_numpy_chunked(q0, q1, RADIUS), max(3, args.repeats // 2))
    row["plain_numpy_16k"] = (cpu / n * 1e9, wall / n * 1e9)
    if numpy_kernel is not None:
        cpu, wall = best_of(lambda: numpy_kernel.shortest_length(q0, q1, RADIUS),
                            max(3, args.repeats // 2))
        row["dubtour_numpy_6bc4556"] = (cpu / n * 1e9, wall / n * 1e9)
    if old is not None:
        cpu, wall = best_of(lambda: old.shortest_length(q0, q1, RADIUS), max(3, args.repeats // 2))
        row["dubtour_5071f33"] = (cpu / n * 1e9, wall / n * 1e9)
    fast = (dubtour.shortest_length(q0, q1, RADIUS) if dubtour is not None
            else core_shortest(q0, q1, core.simd_level()))
    plain = plain_numpy_lengths(q0, q1, RADIUS)
    row["plain_vs_dubtour_max_rel"] = float(np.max(np.abs(plain - fast) / (1 + fast)))
    if space is None:
        return row
    k = min(args.ompl_n, n)
    rows = ompl_rows(q0[:k], q1[:k])
    cpu = wall = cpu_set = wall_set = float("inf")
    for _ in range(5):  # interleaved, so both loops see the same machine
        c, w = best_of(lambda: ompl_lengths(space, rows), 1)
        cpu, wall = min(cpu, c), min(wall, w)
        c, w = best_of(lambda: ompl_lengths(space, rows, setters_only=True), 1)
        cpu_set, wall_set = min(cpu_set, c), min(wall_set, w)
    row["ompl"] = (cpu / k * 1e9, wall / k * 1e9)
    row["ompl_distance_only"] = ((cpu - cpu_set) / k * 1e9, (wall - wall_set) / k * 1e9)
    c = min(args.check, n)
    peer = np.array(ompl_lengths(space, ompl_rows(q0[:c], q1[:c])))
    err = np.abs(fast[:c] - peer) / (1 + peer)
    row["ompl_check"] = {"pairs": c, "max_rel": float(err.max()),
                         "over_1e-9": int((err > 1e-9).sum())}
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=1_000_000, help="pairs for the batch timings")
    ap.add_argument("--ompl-n", type=int, default=200_000, help="pairs for the OMPL loop")
    ap.add_argument("--repeats", type=int, default=9, help="repeats of each batch timing")
    ap.add_argument("--quick", action="store_true",
                    help="10^5 pairs, 3 repeats, 2x10^4 OMPL calls, memory at 10^6 only")
    ap.add_argument("--check", type=int, default=20_000, help="pairs checked against OMPL")
    ap.add_argument("--json", help="also write the results to this file")
    args = ap.parse_args(argv)
    if args.quick:
        args.n, args.ompl_n, args.repeats = 100_000, 20_000, 3
    memory_sizes = [10**6] if args.quick else [10**6, 10**7]

    space = ompl_space()
    old = numpy_kernel = None
    if dubtour is not None:
        from check_kernel import old_kernel  # next to this file, on sys.path as a script

        old = old_kernel()  # the kernel before the speed work, from git, if this is a checkout
        numpy_kernel = old_kernel("6bc4556")  # the last NumPy kernel, replaced by kernel.py
    res = {"machine": machine(), "n": args.n, "ompl_n": args.ompl_n, "repeats": args.repeats,
           "radius": RADIUS, "distributions": {}}
    m = res["machine"]
    print(f"{m['cpu']}, {m['cores']} cores, Python {m['python']}, NumPy {m['numpy']}, "
          f"SIMD {m['simd']} (of {', '.join(m['simd_levels'])}), "
          f"load average {m['load_average'][0]:.2f}")
    print(f"{args.n} pairs, best of {args.repeats}; ns per pair, CPU time (wall time)\n")
    for name, half_width in DISTRIBUTIONS.items():
        q0, q1 = pairs(args.n, half_width, seed=1 if name == "near" else 2)
        res["distributions"][name] = measure(q0, q1, args, space, old, numpy_kernel)

    if dubtour is not None:
        res["scalar_us"] = scalar_call_us(dubtour.shortest_length, 5)
        if old is not None:
            res["scalar_us_5071f33"] = scalar_call_us(old.shortest_length, 5)
        res["cold_start_s"] = cold_start()
        res["memory"] = {str(n): {w: peak_memory(n, w) for w in ("dubtour", "plain_numpy")
                                  if w == "dubtour" or n <= 10**6}
                         for n in memory_sizes}
    res["load_average_after"] = os.getloadavg()
    report(res)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)
    checks = [r.get("ompl_check", {}).get("over_1e-9", 0) for r in res["distributions"].values()]
    return 1 if any(checks) else 0


def report(res: dict) -> None:
    def cell(v):
        return f"{v[0]:7.1f} ({v[1]:6.1f})"

    head = f"{'':24s}" + "".join(f"{name:>20s}" for name in res["distributions"])
    print(head)
    rows = [("dubtour.shortest_length", "dubtour"), ("plain NumPy (all words)", "plain_numpy"),
            ("plain NumPy, 16k chunks", "plain_numpy_16k"),
            ("NumPy kernel (6bc4556)", "dubtour_numpy_6bc4556"),
            ("dubtour before (5071f33)", "dubtour_5071f33"),
            ("OMPL set + distance", "ompl"), ("OMPL distance alone", "ompl_distance_only")]
    for label, key in rows:
        vals = [r.get(key) for r in res["distributions"].values()]
        if any(v is None for v in vals):
            continue
        print(f"{label:24s}" + "".join(f"{cell(v):>20s}" for v in vals))
    dists = list(res["distributions"].values())
    for key in dists[0]["core"]:
        vals = [r["core"][key]["ns"] for r in dists]
        print(f"{'_core.shortest ' + key:24s}" + "".join(f"{cell(v):>20s}" for v in vals))
    print("ratio to plain NumPy (all words), CPU time; two threads: wall time")
    for key in dists[0]["core"]:
        col = 1 if dists[0]["core"][key].get("threads") else 0
        vals = [r["core"][key]["ns"][col] / r["plain_numpy"][col] for r in dists]
        print(f"{'  ' + key:24s}" + "".join(f"{v:19.3f}x" for v in vals))
    for name, r in res["distributions"].items():
        for key, c in r["core"].items():
            if "redone" in c and key != "scalar":
                print(f"check {name}, {key}: max |L - L_scalar| / (1 + L) = "
                      f"{c['max_rel_vs_scalar']:.1e}; pairs redone by the scalar kernel "
                      f"{100 * c['redone']:.3f}%")
    level = f"{res['machine']['simd']}"
    if "ompl_distance_only" in dists[0]:
        vals = [r["ompl_distance_only"][0] / r["core"][level]["ns"][0] for r in dists]
        print(f"{'OMPL distance / ' + level:24s}" + "".join(f"{v:19.2f}x" for v in vals))
    for name, r in res["distributions"].items():
        if "ompl_check" in r:
            c = r["ompl_check"]
            print(f"check {name}: {c['pairs']} pairs vs OMPL, max |L - L_ompl| / (1 + L) = "
                  f"{c['max_rel']:.1e}, {c['over_1e-9']} over 1e-9; plain NumPy vs dubtour "
                  f"max {r['plain_vs_dubtour_max_rel']:.1e}")
    print(f"load average after: {res['load_average_after'][0]:.2f}")
    if "dubtour" not in dists[0]:
        return
    for label, key in (("plain NumPy / dubtour", "plain_numpy"),
                       ("plain 16k / dubtour", "plain_numpy_16k"),
                       ("NumPy kernel / dubtour", "dubtour_numpy_6bc4556"),
                       ("5071f33 / dubtour", "dubtour_5071f33"), ("OMPL / dubtour", "ompl"),
                       ("OMPL distance / dubtour", "ompl_distance_only")):
        vals = [(r[key][0] / r["dubtour"][0]) if key in r else None
                for r in res["distributions"].values()]
        if None not in vals:
            print(f"{label:24s}" + "".join(f"{v:19.2f}x" for v in vals))
    print(f"\nscalar call (one pair): {res['scalar_us']:.1f} us"
          + (f" (5071f33: {res['scalar_us_5071f33']:.1f} us)" if "scalar_us_5071f33" in res
             else ""))
    for name, s in res["cold_start_s"].items():
        print(f"cold start, {name}: {s * 1e3:.0f} ms (best of 5, wall)")
    for n, by in res["memory"].items():
        for which, mem in by.items():
            print(f"peak memory beyond input and output, {which}, {int(n):.0e} pairs: "
                  f"{mem['extra_bytes'] / 2**20:.1f} MiB (input {mem['input_bytes'] / 2**20:.0f}"
                  f" MiB, output {mem['output_bytes'] / 2**20:.0f} MiB)")


if __name__ == "__main__":
    sys.exit(main())
