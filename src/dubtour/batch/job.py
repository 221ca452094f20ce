"""The job: options, the output and its parts folder, the chunk loop, the summary."""

from __future__ import annotations

import os
import shutil
import sys
import time
from dataclasses import dataclass, field

import numpy as np
import pyarrow as pa
import pyarrow.csv as pcsv
import pyarrow.parquet as pq

from ..tour_exact import compiled_on_disk
from .errors import BatchError
from .executors import DEFAULT_GRID, Dask, Threads, default_workers, solve_payload
from .parts import OUTPUT_FORMATS, PartStore, count_errors
from .progress import Progress
from .readers import Source, open_source, rechunk, suffix_format
from .rows import Chunk, Layout, finish, prepare

DEFAULT_CHUNK_SIZE = 2048
"""Rows a chunk. A chunk costs a few hundred bytes a row wherever it is held; each is written
and synced as a part of its own, which costs ~3 ms, so chunks much smaller than this spend a
noticeable share of the run on that (256: 13,500 tours/s against 17,500 for 10^5 problems)."""
_EXAMPLES = 5


@dataclass
class BatchSummary:
    """What a batch run did."""

    output: str
    rows: int
    """Rows in the output."""
    errors: int
    """Rows whose ``error`` is not empty."""
    examples: list[str] = field(default_factory=list)
    """The first few errors, as ``row N: message`` (rows counted from 1)."""
    resumed_rows: int = 0
    """Rows that an earlier, interrupted run had already done."""
    seconds: float = 0.0

    @property
    def exit_status(self) -> int:
        return 0 if self.errors == 0 else 1



def _fingerprint(path: str) -> dict:
    st = os.stat(path)
    return {"input": os.path.abspath(path), "input_size": st.st_size,
            "input_mtime_ns": st.st_mtime_ns}


def _check_options(workers, chunk_size, scheduler, grid) -> None:
    for name, value, low in (("workers", workers, 1), ("chunk_size", chunk_size, 1),
                             ("grid", grid, 8)):
        if value is not None and (not isinstance(value, int | np.integer) or value < low):
            raise BatchError(f"{name}: expected an integer >= {low}, got {value!r}")
    if workers is not None and scheduler is not None:
        raise BatchError("workers: a Dask cluster (scheduler) brings its own workers; give "
                         "one or the other")


def run(input_path: str, output: str, *, resume: bool = False, workers: int | None = None,
        chunk_size: int | None = None, scheduler: str | None = None, grid: int | None = None,
        progress: bool | None = None, stream=None, progress_interval: float = 5.0
        ) -> BatchSummary:
    """Solve every problem of ``input_path`` and write ``output`` (see the module docstring).

    ``workers``: solver threads in this process (default: every core).
    ``scheduler``: a Dask scheduler address instead. ``progress``: a bar (True), plain lines
    (False) or a bar only when ``stream`` (default stderr) is a terminal (None).
    Raises :class:`BatchError` when the job cannot run; bad rows are reported in the output.
    """
    t0 = time.monotonic()
    stream = sys.stderr if stream is None else stream
    input_path, output = os.fspath(input_path), os.fspath(output)
    _check_options(workers, chunk_size, scheduler, grid)
    kind = suffix_format(output, OUTPUT_FORMATS, "output")
    folder = os.path.dirname(os.path.abspath(output))
    if not os.path.isdir(folder):
        raise BatchError(f"output {output!r}: folder {folder!r} does not exist")
    source = open_source(input_path)
    layout = Layout.of(source)
    schema = layout.output_schema(source)
    if kind == "csv":
        nested = [f.name for f in schema if pa.types.is_nested(f.type)]
        if nested:
            raise BatchError(f"output {output!r}: column {nested[0]!r} is nested and cannot be "
                             "written to CSV; write Parquet")
    store = PartStore(output, kind, schema)
    fp = _fingerprint(input_path)

    manifest = None
    if os.path.exists(output):
        if not resume:
            raise BatchError(f"output {output!r} exists; remove it, choose another name, or "
                             "give --resume")
        manifest = store.load() if os.path.isdir(store.parts) else None
        if manifest is not None and not manifest.get("finished"):
            raise BatchError(f"output {output!r} exists beside an unfinished {store.parts!r}; "
                             "remove one of them")
        if manifest is not None:
            shutil.rmtree(store.parts)  # killed after the output was in place
        errors = count_errors(output, kind)
        rows = pq.ParquetFile(output).metadata.num_rows if kind == "parquet" else None
        if rows is None:
            rows = pcsv.read_csv(output, convert_options=pcsv.ConvertOptions(
                include_columns=["error"], column_types={"error": pa.string()})).num_rows
        print(f"dubtour batch: {output} is already complete", file=stream)
        return BatchSummary(output, rows, errors, [], rows, time.monotonic() - t0)
    if os.path.isdir(store.parts):
        if not resume:
            raise BatchError(f"{store.parts!r} holds an interrupted run; give --resume to "
                             "finish it, or remove the folder to start over")
        manifest = store.load()
    # Connect before any folder is made: a scheduler that cannot be reached leaves nothing.
    dask = Dask(scheduler) if scheduler is not None else None
    if manifest is not None:
        for key in ("input_size", "input_mtime_ns"):
            if manifest.get(key) != fp[key]:
                raise BatchError(f"input {input_path!r} changed since the interrupted run "
                                 f"({key.removeprefix('input_')}); remove {store.parts!r} to "
                                 "start over")
        if manifest.get("output_format") != kind:  # pragma: no cover - same suffix, same kind
            raise BatchError(f"{store.parts!r} was written for another output format")
        if grid is not None and grid != manifest["grid"]:
            raise BatchError(f"grid: the interrupted run used grid={manifest['grid']}; resume "
                             "with the same grid, or remove the folder to start over")
        grid = manifest["grid"]
        store.manifest = manifest
        store.clean(manifest["parts"])
    else:
        grid = DEFAULT_GRID if grid is None else int(grid)
        if os.path.isdir(store.parts):
            shutil.rmtree(store.parts)  # killed before its first manifest: nothing kept
        os.makedirs(store.parts)
        store.manifest = {"format": 1, **fp, "output_format": kind, "grid": grid, "parts": 0,
                          "rows": 0, "errors": 0, "examples": [], "finished": False}
        store.save()
    m = store.manifest
    resumed = m["rows"]
    if not m["finished"]:
        _solve_all(source, layout, schema, store, chunk_size or DEFAULT_CHUNK_SIZE, workers,
                   dask, grid, Progress(source.total, resumed, stream, progress,
                                             progress_interval, errors=m["errors"]))
    store.assemble(m["parts"])
    return BatchSummary(output, m["rows"], m["errors"], list(m["examples"]), resumed,
                        time.monotonic() - t0)



def _solve_all(source: Source, layout: Layout, schema: pa.Schema, store: PartStore,
               chunk_size: int, workers: int | None, dask: Dask | None, grid: int,
               progress: Progress) -> None:
    m = store.manifest
    raw = rechunk(source.tables(chunk_size), chunk_size, skip=m["rows"])
    next_index, next_row, next_write = m["parts"], m["rows"], m["parts"]
    pending: dict[int, tuple[Chunk, object]] = {}
    ready: dict[int, tuple[pa.Table, list]] = {}
    warned: set[str] = set()
    exhausted = False
    if dask is not None:
        executor = dask
    else:
        if not compiled_on_disk():
            progress.note("compiling the solver for this machine (first run only, about "
                          "half a minute)...")
        executor = Threads(workers or default_workers())
    window = 2 * executor.capacity
    try:
        while True:
            while not exhausted and len(pending) + len(ready) < window:
                try:
                    t = next(raw)
                except StopIteration:
                    exhausted = True
                    break
                except (OSError, pa.ArrowException, UnicodeDecodeError, EOFError) as exc:
                    raise BatchError(f"input {source.path!r}: read failed after row "
                                     f"{next_row:,}: {exc}") from None
                chunk = prepare(t, layout, schema, next_index, next_row)
                for col, value in chunk.degrees_like.items():
                    if col not in warned:
                        warned.add(col)
                        progress.note(f"{col} is read in radians, but it holds {value:g} "
                                      f"(more than a full turn): if its headings are degrees, "
                                      f"name the column {col}_deg")
                next_index += 1
                next_row += t.num_rows
                if chunk.solve.size == 0:
                    ready[chunk.index] = finish(chunk, solve_payload(chunk.payload))
                else:
                    pending[chunk.index] = (chunk, executor.submit(chunk.index,
                                                                   chunk.payload, grid))
            while next_write in ready:
                table, bad = ready.pop(next_write)
                store.write_part(next_write, table)
                next_write += 1
                m["parts"] = next_write
                m["rows"] += table.num_rows
                m["errors"] += len(bad)
                room = _EXAMPLES - len(m["examples"])
                m["examples"] += [f"row {r + 1}: {e}" for r, e in bad[:max(room, 0)]]
                store.save()
                progress.update(table.num_rows, len(bad))
            if not pending:
                if exhausted:
                    break
                continue
            futures = {f: i for i, (_, f) in pending.items()}
            for f in executor.wait(list(futures)):
                i = futures[f]
                chunk, _ = pending.pop(i)
                try:
                    result = f.result()
                except Exception as exc:
                    raise BatchError(
                        f"solving rows {chunk.first_row + 1:,}.. failed in a worker "
                        f"({type(exc).__name__}: {exc}); the rows done are kept, run "
                        "again with --resume") from None
                ready[i] = finish(chunk, result)
        m["finished"] = True
        store.save()
    finally:
        executor.close()
        progress.close()

