"""Throughput and peak memory of ``dubtour batch``, beside the per-problem exact solver.

    python benchmarks/bench_batch.py                       # 10^4 and 10^6 problems
    python benchmarks/bench_batch.py --sizes 10000 100000 --budget 900 --profile

Random problems: start, goal and target in a box of +-3 radii (radius 1), headings uniform,
la in [0, 1], lb in [-0.3, 1] with la + lb >= 0, all six words. Each size is written to a
Parquet file and solved by ``dubtour batch`` in a subprocess (all cores unless --workers);
the peak memory is the largest sum of the resident sets of that process and its workers,
sampled every 0.25 s (psutil), and ru_maxrss of the largest single process. A size whose
estimated time (from the previous size's rate) exceeds --budget seconds is run for --partial
seconds, killed, and its rate taken from the rows on disk (the batch output is resumable, so
this is an honest sample of the same job). The per-problem solver is ``dubtour.solve_tour`` in
a Python loop on --sample problems, in this process, on one core.

With ``--peer SRC`` (the src directory of another checkout, its core built there), each size's
job is also run by that dubtour, right after this one's on the same input, and the ratio of the
two rates is printed: the comparison that survives the shared machine's drift.

    python benchmarks/bench_batch.py --sizes 1000000 --peer /path/to/main/src

``--peer-python PY`` runs the peer's job with another interpreter: the tree from before the
native core (0e46932, Numba) needs its own virtual environment.

    python benchmarks/bench_batch.py --peer OLD/src --peer-python OLD/bin/python

Whichever job runs second tends to be faster by a few per cent (measured 2–3 % here), so with
``--rounds R`` each size runs R pairs in alternating order (this then the peer, then the peer
then this, ...) and the median of the pairs' ratios is printed with each side's best rate.

    python benchmarks/bench_batch.py --sizes 1000000 --sample 10 --peer OLD/src --rounds 4
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import platform
import pstats
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from _common import cpu_model

import dubtour
from dubtour.batch import DEFAULT_CHUNK_SIZE


def problems(n: int, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    la = rng.uniform(0, 1, n)
    lb = np.maximum(rng.uniform(-0.3, 1, n), -la)
    return {
        "start_x": rng.uniform(-3, 3, n), "start_y": rng.uniform(-3, 3, n),
        "start_heading": rng.uniform(0, 2 * np.pi, n),
        "goal_x": rng.uniform(-3, 3, n), "goal_y": rng.uniform(-3, 3, n),
        "goal_heading": rng.uniform(0, 2 * np.pi, n),
        "target_x": rng.uniform(-3, 3, n), "target_y": rng.uniform(-3, 3, n),
        "radius": np.ones(n), "approach": la, "depart": lb,
    }


def write_input(path: str, n: int, seed: int = 0) -> None:
    step = 100_000
    with pq.ParquetWriter(path, pa.table(problems(1, 0)).schema) as w:
        for k, lo in enumerate(range(0, n, step)):
            w.write_table(pa.table(problems(min(step, n - lo), seed * 1000 + k)))


class TreeMemory:
    """Peak of the summed RSS of a process and its descendants, sampled in a thread."""

    def __init__(self, pid: int):
        try:
            import psutil
        except ImportError:
            self.psutil = None
            return
        self.psutil, self.root, self.peak, self.stop = psutil, psutil.Process(pid), 0, False
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self):
        while not self.stop:
            try:
                procs = [self.root, *self.root.children(recursive=True)]
                total = 0
                for p in procs:
                    try:
                        total += p.memory_info().rss
                    except self.psutil.Error:
                        pass
                self.peak = max(self.peak, total)
            except self.psutil.Error:
                return
            time.sleep(0.25)

    def close(self) -> float | None:
        if self.psutil is None:
            return None
        self.stop = True
        self.thread.join()
        return self.peak / 2**20


def run_batch(inp: str, out: str, args, limit: float | None, src: str | None = None,
              python: str | None = None) -> dict:
    cmd = [python or sys.executable, "-m", "dubtour.cli", "batch", inp, "--out", out]
    if args.chunk_size:
        cmd += ["--chunk-size", str(args.chunk_size)]
    if args.workers:
        cmd += ["--workers", str(args.workers)]
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    before, cpu0 = usage.ru_maxrss, usage.ru_utime + usage.ru_stime
    t0 = time.perf_counter()
    env = dict(os.environ, PYTHONPATH=src) if src else None
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, env=env)
    mem = TreeMemory(proc.pid)
    killed = False
    try:
        proc.wait(timeout=limit)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        killed = True
    seconds = time.perf_counter() - t0
    peak = mem.close()
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    maxrss, cpu = usage.ru_maxrss, usage.ru_utime + usage.ru_stime - cpu0
    stdout, stderr = proc.communicate()
    if killed:
        with open(out + ".parts/_manifest.json") as f:
            rows = json.load(f)["rows"]
    else:
        if proc.returncode not in (0, 1):
            raise SystemExit(f"batch failed ({proc.returncode}):\n{stderr}")
        rows = pq.ParquetFile(out).metadata.num_rows
    return {"command": " ".join(cmd[1:]), "rows": rows, "seconds": seconds,
            "rate": rows / seconds, "cpu_seconds": cpu, "cpu_us_per_row": cpu / rows * 1e6,
            "complete": not killed, "peak_tree_mb": peak,
            "max_single_rss_mb": (maxrss if maxrss > before else before) / 1024,
            "stdout": stdout.strip()}


def per_problem(sample: int, seed: int = 99) -> float:
    p = problems(sample, seed)
    dubtour.solve_tour((0, 0, 0), (3, 1, 2), (1, 1), 1.0)  # warm up (loads compiled code)
    t0 = time.perf_counter()
    for i in range(sample):
        dubtour.solve_tour((p["start_x"][i], p["start_y"][i], p["start_heading"][i]),
                           (p["goal_x"][i], p["goal_y"][i], p["goal_heading"][i]),
                           (p["target_x"][i], p["target_y"][i]), 1.0,
                           approach=p["approach"][i], depart=p["depart"][i])
    return sample / (time.perf_counter() - t0)


def one_chunk(n: int, profile: bool, workers: int | None = 1) -> tuple[float, str]:
    p = problems(n, 7)
    call = dict(start=np.c_[p["start_x"], p["start_y"], p["start_heading"]],
                goal=np.c_[p["goal_x"], p["goal_y"], p["goal_heading"]],
                target=np.c_[p["target_x"], p["target_y"]], radius=p["radius"])
    kw = dict(approach=p["approach"], depart=p["depart"], workers=workers)
    dubtour.solve_tours(*(v[:2] for v in call.values()), approach=kw["approach"][:2],
                        depart=kw["depart"][:2])  # warm up (loads the compiled solver)
    t0 = time.perf_counter()
    dubtour.solve_tours(*call.values(), **kw)
    rate = n / (time.perf_counter() - t0)
    text = ""
    if profile:
        prof = cProfile.Profile()
        prof.enable()
        dubtour.solve_tours(*call.values(), **kw)
        prof.disable()
        s = io.StringIO()
        pstats.Stats(prof, stream=s).sort_stats("tottime").print_stats(18)
        text = s.getvalue()
    return rate, text


def clear(path: str) -> None:
    """Remove a benchmark file and its parts directory, if there."""
    if os.path.exists(path):
        os.unlink(path)
    shutil.rmtree(path + ".parts", ignore_errors=True)


def machine() -> dict:
    model = cpu_model()
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, cwd=os.path.dirname(os.path.abspath(__file__))
                                ).stdout.strip()
    except OSError:
        commit = ""
    return {"cpu": model, "nproc": os.cpu_count(), "commit": commit,
            "python": platform.python_version(), "numpy": np.__version__, "pyarrow": pa.__version__,
            "dubtour": dubtour.__version__, "load_average": os.getloadavg()}


def this_job(inp: str, out: str, args, limit, n: int) -> dict:
    clear(out)
    r = run_batch(inp, out, args, limit)
    r["n"] = n
    r["estimated_seconds"] = n / r["rate"]
    done = "complete" if r["complete"] else f"killed after {r['seconds']:.0f} s"
    print(f"N={n:,}: {r['rows']:,} rows in {r['seconds']:.1f} s ({done}), "
          f"{r['rate']:,.0f} tours/s ({r['cpu_us_per_row']:.1f} us of CPU a row), "
          f"est. {r['estimated_seconds'] / 60:.1f} min for all; "
          f"peak tree RSS {r['peak_tree_mb']:.0f} MB, largest process "
          f"{r['max_single_rss_mb']:.0f} MB", flush=True)
    return r


def peer_job(inp: str, out: str, args, limit) -> dict:
    clear(out)
    other = run_batch(inp, out, args, limit, args.peer, args.peer_python)
    print(f"    peer {args.peer}: {other['rows']:,} rows in {other['seconds']:.1f} s, "
          f"{other['rate']:,.0f} tours/s ({other['cpu_us_per_row']:.1f} us of CPU a row)",
          flush=True)
    return other


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10_000, 1_000_000])
    ap.add_argument("--chunk-size", type=int, default=None,
                    help="Passed to dubtour batch (default: its own default).")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--budget", type=float, default=900.0,
                    help="Longest full run (s); beyond it, sample for --partial seconds.")
    ap.add_argument("--partial", type=float, default=180.0)
    ap.add_argument("--sample", type=int, default=300, help="Problems for solve_tour's loop.")
    ap.add_argument("--profile", action="store_true", help="cProfile one chunk.")
    ap.add_argument("--json", help="Also write the results here.")
    ap.add_argument("--peer", help="src directory of another dubtour checkout: its job runs too")
    ap.add_argument("--peer-python", help="the interpreter for --peer's job (default: this one), "
                    "e.g. the venv of a tree with other dependencies")
    ap.add_argument("--rounds", type=int, default=1,
                    help="With --peer: pairs of jobs a size, in alternating order.")
    args = ap.parse_args()

    report = {"machine": machine(), "sizes": []}
    print(json.dumps(report["machine"]), flush=True)
    size = args.chunk_size or DEFAULT_CHUNK_SIZE
    rate, prof = one_chunk(size, args.profile)
    report["one_chunk_one_core"] = rate
    print(f"solve_tours, one chunk of {size}, one core: {rate:,.0f} tours/s", flush=True)
    every, _ = one_chunk(8 * size, False, None)
    report["one_call_every_core"] = every
    print(f"solve_tours, one call of {8 * size}, every core (threads): {every:,.0f} tours/s",
          flush=True)
    loop = per_problem(args.sample)
    report["solve_tour_loop"] = loop
    print(f"solve_tour in a loop ({args.sample} problems, one core): {loop:,.0f} tours/s",
          flush=True)
    tmp = tempfile.mkdtemp(prefix="bench-batch-")
    try:
        last_rate = None
        for n in args.sizes:
            inp = os.path.join(tmp, f"in-{n}.parquet")
            out = os.path.join(tmp, f"out-{n}.parquet")
            write_input(inp, n)
            limit = None
            if last_rate and n / last_rate > args.budget:
                limit = args.partial
            pairs = []
            for k in range(args.rounds if args.peer else 1):
                peer_first = k % 2 == 1
                if peer_first:
                    other = peer_job(inp, out, args, limit)
                r = this_job(inp, out, args, limit, n)
                if args.peer and not peer_first:
                    other = peer_job(inp, out, args, limit)
                if args.peer:
                    r["peer"] = other
                    r["peer_first"] = peer_first
                    pairs.append(r)
                    print(f"    this / peer = {r['rate'] / other['rate']:.3f} (wall), "
                          f"{other['cpu_us_per_row'] / r['cpu_us_per_row']:.3f} (CPU)"
                          f"{', the peer first' if peer_first else ''}", flush=True)
                report["sizes"].append(r)
                last_rate = r["rate"]
            if len(pairs) > 1:
                wall = sorted(p["rate"] / p["peer"]["rate"] for p in pairs)
                cpu = sorted(p["peer"]["cpu_us_per_row"] / p["cpu_us_per_row"] for p in pairs)
                print(f"N={n:,}, {len(pairs)} pairs: this / peer median {np.median(wall):.3f} "
                      f"(wall; {wall[0]:.3f} .. {wall[-1]:.3f}), {np.median(cpu):.3f} (CPU); "
                      f"best {max(p['rate'] for p in pairs):,.0f} against "
                      f"{max(p['peer']['rate'] for p in pairs):,.0f} tours/s", flush=True)
            clear(inp)
            clear(out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    report["machine"]["load_average_after"] = os.getloadavg()
    if prof:
        print(prof)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=1)


if __name__ == "__main__":
    main()
