"""Executors: where chunks are solved (threads of this process, or a Dask cluster).

:func:`solve_payload` is the work one chunk costs; it is what runs on a worker.
"""

from __future__ import annotations

import concurrent.futures as cf
import os

import numpy as np

from ..errors import install_hint
from ..tour import CODED, solve_tours_coded
from .errors import BatchError

DEFAULT_GRID = 128


def solve_payload(payload: dict, grid: int = DEFAULT_GRID) -> dict:
    """Solve the valid rows of one chunk; a problem the solver raises on is isolated and named.

    Returns the arrays of :func:`dubtour.tour.solve_tours_coded` (the text columns as indices
    into ``CODED``'s names) plus ``failed``, {position: message}.
    """
    n = payload["radius"].shape[0]
    none = {k: len(names) - 1 for k, names in CODED.items()}  # the index of ""
    if n == 0:
        return {"heading": np.zeros(0), "length": np.zeros(0), "legs_length": np.zeros(0),
                **{k: np.zeros(0, np.int64) for k in CODED}, "infimum_heading": np.zeros(0),
                "infimum_length": np.zeros(0), "failed": {}}
    words, index = payload["words"], payload["word_index"]

    def one(rows):
        w = words[0] if len(words) == 1 else [words[k] for k in index[rows]]
        return solve_tours_coded(payload["start"][rows], payload["goal"][rows],
                           payload["target"][rows], payload["radius"][rows],
                           approach=payload["approach"][rows], depart=payload["depart"][rows],
                           words=w, grid=grid, workers=1)  # the pool's threads share the cores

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
                          "legs_length": np.array([np.inf]),
                          **{k: np.array([v]) for k, v in none.items()},
                          "infimum_heading": np.array([np.nan]),
                          "infimum_length": np.array([np.inf])})
    out = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    out["failed"] = failed
    return out


class Threads:
    """Solver threads in this process (all cores by default). The compiled solver releases
    the GIL for the length of a chunk, so threads share the cores as processes did, without
    an interpreter, the libraries and the compiled code to load in each, and without copying
    the chunks between processes."""

    def __init__(self, workers: int):
        self.capacity = workers
        self.pool = cf.ThreadPoolExecutor(max_workers=workers,
                                          thread_name_prefix="dubtour-batch")

    def submit(self, index, payload, grid):
        return self.pool.submit(solve_payload, payload, grid)

    def wait(self, futures):
        done, _ = cf.wait(futures, return_when=cf.FIRST_COMPLETED)
        return done

    def close(self):
        # a chunk already being solved runs to its end (a fraction of a second); the rest
        # are dropped
        self.pool.shutdown(wait=True, cancel_futures=True)


CONNECT_TIMEOUT = 5.0
"""Seconds to wait for a Dask scheduler (or Dask's own connect timeout, if shorter)."""
_PROTOCOLS = ("tcp", "tls", "ws", "wss", "ucx", "inproc")


def check_address(address: str) -> None:
    """Refuse what is not a Dask scheduler address (``tcp://host:port``), before connecting."""
    example = "expected protocol://host:port, e.g. tcp://127.0.0.1:8786"
    scheme, sep, rest = address.partition("://")
    if not sep:
        scheme, rest = "tcp", address
    if scheme not in _PROTOCOLS:
        raise BatchError(f"scheduler {address!r}: unknown protocol {scheme!r} "
                         f"({', '.join(_PROTOCOLS)}); {example}")
    if scheme == "inproc":
        return
    host, sep, port = rest.rpartition(":")
    if not sep or not host or any(c.isspace() or c in "/?#@" for c in host) or \
            not port.isdigit() or not 0 < int(port) < 65536:
        raise BatchError(f"scheduler {address!r}: not a Dask scheduler address; {example}")


class Dask:
    def __init__(self, address: str):
        check_address(address)
        try:
            import dask
            import distributed
        except ImportError:
            raise BatchError("--scheduler needs dask.distributed: "
                             f"{install_hint('batch')}") from None
        self.distributed = distributed
        timeout = min(CONNECT_TIMEOUT, dask.utils.parse_timedelta(
            dask.config.get("distributed.comm.timeouts.connect"), default="seconds"))
        try:
            self.client = distributed.Client(address, set_as_default=False, timeout=timeout)
        except Exception as exc:  # noqa: BLE001 - refused, unknown host, timed out, ...
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise BatchError(f"cannot connect to the Dask scheduler at {address!r} within "
                             f"{timeout:g} s: {reason}") from None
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


def default_workers() -> int:
    """Every core this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1
