"""Executors: where chunks are solved (this process, worker processes, a Dask cluster).

:func:`solve_payload` is the work one chunk costs; it is what runs on a worker.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import os
import threading
import time

import numpy as np

from ..tour import solve_tours
from .errors import BatchError

DEFAULT_GRID = 128
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                "NUMEXPR_NUM_THREADS", "VECLIB_MAXIMUM_THREADS")


def solve_payload(payload: dict, grid: int = DEFAULT_GRID) -> dict:
    """Solve the valid rows of one chunk; a problem the solver raises on is isolated and named.

    Returns the arrays of :func:`dubtour.solve_tours` plus ``failed``, {position: message}.
    """
    n = payload["radius"].shape[0]
    if n == 0:
        return {"heading": np.zeros(0), "length": np.zeros(0), "legs_length": np.zeros(0),
                "inbound_word": np.zeros(0, "<U3"), "outbound_word": np.zeros(0, "<U3"),
                "optimum": np.zeros(0, "<U10"), "failed": {}}
    words, index = payload["words"], payload["word_index"]

    def one(rows):
        w = words[0] if len(words) == 1 else [words[k] for k in index[rows]]
        return solve_tours(payload["start"][rows], payload["goal"][rows],
                           payload["target"][rows], payload["radius"][rows],
                           approach=payload["approach"][rows], depart=payload["depart"][rows],
                           words=w, grid=grid)

    try:
        out = one(np.arange(n))
        out["failed"] = {}
        return out
    except Exception:  # noqa: BLE001 - isolate the row that breaks the chunk, keep the rest
        pass
    parts, failed = [], {}
    for i in range(n):
        try:
            parts.append(one(np.array([i])))
        except Exception as exc:  # noqa: BLE001
            failed[i] = f"solver failed: {type(exc).__name__}: {exc}"
            parts.append({"heading": np.array([np.nan]), "length": np.array([np.inf]),
                          "legs_length": np.array([np.inf]), "inbound_word": np.array([""]),
                          "outbound_word": np.array([""]), "optimum": np.array([""])})
    out = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    out["failed"] = failed
    return out



def _watch_parent(parent: int) -> None:
    # A worker whose parent was killed (kill -9) exits instead of lingering.
    def watch():
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


class Inline:
    capacity = 1

    def submit(self, index, payload, grid):
        f: cf.Future = cf.Future()
        try:
            f.set_result(solve_payload(payload, grid))
        except BaseException as exc:  # noqa: BLE001 - handed back like a worker's failure
            f.set_exception(exc)
        return f

    def wait(self, futures):
        return set(futures)

    def close(self):
        pass


class Local:
    def __init__(self, workers: int):
        self.capacity = workers
        self.pool = cf.ProcessPoolExecutor(
            max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
            initializer=_watch_parent, initargs=(os.getpid(),))

    def submit(self, index, payload, grid):
        return self.pool.submit(solve_payload, payload, grid)

    def wait(self, futures):
        done, _ = cf.wait(futures, return_when=cf.FIRST_COMPLETED)
        return done

    def close(self):
        self.pool.shutdown(wait=True, cancel_futures=True)


class Dask:
    def __init__(self, address: str):
        try:
            import distributed
        except ImportError:
            raise BatchError("--scheduler needs dask.distributed: pip install "
                             "'dubtour[batch]'") from None
        self.distributed = distributed
        try:
            # The connect timeout is Dask's own setting, distributed.comm.timeouts.connect.
            self.client = distributed.Client(address, set_as_default=False)
        except (OSError, ValueError, TypeError) as exc:
            raise BatchError(f"cannot connect to the Dask scheduler at {address!r}: "
                             f"{exc}") from None
        self.capacity = max(1, sum(self.client.nthreads().values()))

    def submit(self, index, payload, grid):
        # Earlier chunks first: the writer waits for them.
        return self.client.submit(solve_payload, payload, grid, pure=False, priority=-index)

    def wait(self, futures):
        with self.client.as_current():
            done, _ = self.distributed.wait(list(futures), return_when="FIRST_COMPLETED")
        return set(done)

    def close(self):
        self.client.close()


@contextlib.contextmanager
def single_threaded_children():
    """Workers inherit one BLAS/OpenMP thread each: the cores are shared out by processes."""
    saved = {k: os.environ.get(k) for k in _THREAD_VARS}
    for k in _THREAD_VARS:
        os.environ[k] = "1"
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v



#: Rows below which one more worker process is not worth starting: a worker takes about a
#: second of CPU to start (an interpreter, NumPy, Arrow, loading the compiled solver), which is
#: what one core spends on ~15,000 tours.
ROWS_PER_WORKER = 16_384


def default_workers(total: int | None, done: int) -> int:
    """Every core, but no more workers than the rows left keep busy (a small job runs here,
    in this process)."""
    cores = len(os.sched_getaffinity(0))
    if total is None:
        return cores
    return max(1, min(cores, (total - done) // ROWS_PER_WORKER))

