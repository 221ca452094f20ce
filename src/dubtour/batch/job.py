"""The job: options, the output and its parts folder, the chunk loop, the summary."""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import sys
import time
from dataclasses import dataclass, field

import numpy as np
import pyarrow as pa

from .columns import NOTE
from .errors import BatchError
from .executors import DEFAULT_GRID, Dask, Threads, default_workers, solve_payload
from .parts import FORMAT, OUTPUT_FORMATS, PartStore, count_errors
from .progress import Progress
from .readers import RowCursor, Source, open_source, suffix_format
from .rows import Chunk, Layout, finish, prepare, problem_digest

DEFAULT_CHUNK_SIZE = 8192
"""Rows a chunk, unless the input is small (auto_chunk_size). A chunk costs a few hundred bytes
a row wherever it is held; each is written and synced as a part of its own, which costs ~3 ms,
so smaller chunks spend a share of the run on that (256: 13,500 tours/s against 17,500 for
10^5 problems; 2,048: 31,640 against 34,386 for 8,192 on 10^6; docs/benchmarks-batch.md)."""
MIN_AUTO_CHUNK = 2048


def auto_chunk_size(total: int | None) -> int:
    """The chunk size of a run that does not choose one: an eighth of the input's rows, within
    MIN_AUTO_CHUNK .. DEFAULT_CHUNK_SIZE, so that a small input still gives every solver thread
    work to the end. It depends on the input alone, so a resumed run cuts the same chunks.

    >>> auto_chunk_size(10_000), auto_chunk_size(40_000), auto_chunk_size(10**6)
    (2048, 5000, 8192)
    """
    if total is None:
        return DEFAULT_CHUNK_SIZE
    return max(MIN_AUTO_CHUNK, min(DEFAULT_CHUNK_SIZE, total // 8))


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



def _identity(path: str) -> dict:
    """What an interrupted run must find again: the input's size and sha256 (read in blocks:
    an edit that keeps the size and the modification time is seen too)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(1 << 20):
            h.update(block)
    return {"input": os.path.abspath(path), "input_size": os.path.getsize(path),
            "input_sha256": h.hexdigest()}


def _check_options(workers, chunk_size, scheduler, grid) -> None:
    for name, value, low in (("workers", workers, 1), ("chunk_size", chunk_size, 1),
                             ("grid", grid, 8)):
        if value is not None and (not isinstance(value, int | np.integer) or value < low):
            raise BatchError(f"{name}: expected an integer >= {low}, got {value!r}")
    if workers is not None and scheduler is not None:
        raise BatchError("workers: a Dask cluster (scheduler) brings its own workers; give "
                         "one or the other")


def _same_file(a: str, b: str) -> bool:
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


@contextlib.contextmanager
def _system_memory_pool():
    """pyarrow's buffers from the C library's allocator while the job runs, then the pool
    before it again. The default (mimalloc) hands the parts' and the join's freed pages back
    and takes fresh ones, each zeroed by the kernel as a 2 MB huge page: 0.37-0.45 s of system
    time for 2x10^5 rows, against 0.12-0.16 s with this pool (docs/benchmarks-batch.md).
    A pool chosen by ARROW_DEFAULT_MEMORY_POOL is kept."""
    if os.environ.get("ARROW_DEFAULT_MEMORY_POOL"):
        yield
        return
    before = pa.default_memory_pool()
    pa.set_memory_pool(pa.system_memory_pool())
    try:
        yield
    finally:
        pa.set_memory_pool(before)


def run(input_path: str, output: str, *, resume: bool = False, workers: int | None = None,
        chunk_size: int | None = None, scheduler: str | None = None, grid: int | None = None,
        progress: bool | None = None, stream=None, progress_interval: float = 5.0
        ) -> BatchSummary:
    """Solve every problem of ``input_path`` and write ``output`` (see the module docstring).

    ``workers``: solver threads in this process (default: every core).
    ``scheduler``: a Dask scheduler address instead. ``progress``: a bar (True), plain lines
    (False) or a bar only when ``stream`` (default stderr) is a terminal (None).
    Raises :class:`BatchError`, with a one-line reason, whenever the job does not complete
    (it cannot start, or an error such as a full disk stops it: the parts done are kept for
    ``resume``); bad rows are reported in the output instead.
    """
    with _system_memory_pool():
        return _run(input_path, output, resume, workers, chunk_size, scheduler, grid, progress,
                    stream, progress_interval)


def _run(input_path, output, resume, workers, chunk_size, scheduler, grid, progress, stream,
         progress_interval) -> BatchSummary:
    t0 = time.monotonic()
    stream = sys.stderr if stream is None else stream
    input_path, output = os.fspath(input_path), os.fspath(output)
    _check_options(workers, chunk_size, scheduler, grid)
    kind = suffix_format(output, OUTPUT_FORMATS, "output")
    if _same_file(input_path, output):
        raise BatchError(f"output {output!r} is the input; choose another name")
    source = open_source(input_path)
    layout = Layout.of(source)
    schema = layout.output_schema(source)
    if kind == "csv":
        nested = [f.name for f in schema if pa.types.is_nested(f.type)]
        if nested:
            raise BatchError(f"output {output!r}: column {nested[0]!r} is nested and cannot be "
                             "written to CSV; write Parquet")
    store = PartStore(output, kind, schema)
    try:
        if os.path.lexists(output):
            return _complete(source, layout, store, resume, stream, t0)
        return _job(source, layout, store, resume, workers, chunk_size, scheduler, grid,
                    progress, stream, progress_interval, t0)
    except OSError as exc:
        reason = exc.strerror or str(exc) or type(exc).__name__
        if exc.filename:
            reason += f": {exc.filename!r}"
        kept = store.manifest.get("part_records") and os.path.isdir(store.parts)
        raise BatchError(_one_line(
            f"the job did not complete: {reason}" + (
                f"; the rows done are kept in {store.parts!r}: run the same command with "
                "--resume to finish" if kept else ""))) from None
    finally:
        store.discard_if_empty()


def _complete(source: Source, layout: Layout, store: PartStore, resume: bool, stream,
              t0: float) -> BatchSummary:
    """The output exists: with ``resume``, report it complete if it is this job's output."""
    output = store.output
    if not resume:
        raise BatchError(f"output {output!r} exists; remove it, choose another name, or "
                         "give --resume")
    finished = None
    if os.path.isdir(store.parts):
        store.lock()
        finished = store.load()
        if finished is None or not finished.get("finished"):
            raise BatchError(f"output {output!r} exists beside an unfinished {store.parts!r}; "
                             "remove one of them")
    rows = _check_output(source, layout, store)
    if finished is not None:
        shutil.rmtree(store.parts)  # killed after the output was in place
    errors = count_errors(output, store.kind)
    print(f"dubtour batch: {output} is already complete", file=stream)
    return BatchSummary(output, rows, errors, [], rows, time.monotonic() - t0)


def _check_output(source: Source, layout: Layout, store: PartStore) -> int:
    """Refuse an existing output that is not this job's: its columns must be the ones this
    job writes and its problem columns, row by row, this input's. Returns its rows."""
    output = store.output
    refuse = f"output {output!r} exists and is not the output of this job"
    try:
        written = open_source(output)
        names = [n for n in written.schema.names if n != NOTE]
        if names != store.schema.names:
            raise BatchError(f"{refuse} (its columns are not the ones this job writes); "
                             "remove it or choose another name")
        mine, rows = problem_digest(source.tables(65536), layout)
        theirs, _ = problem_digest(written.tables(65536), layout)
    except BatchError as exc:
        if str(exc).startswith(refuse):
            raise
        raise BatchError(f"{refuse} ({_one_line(exc)})") from None
    if mine != theirs:
        raise BatchError(f"{refuse} (its problems are not those of {source.path!r}); remove "
                         "it or choose another name")
    return rows


def _job(source: Source, layout: Layout, store: PartStore, resume: bool, workers, chunk_size,
         scheduler, grid, progress, stream, progress_interval, t0) -> BatchSummary:
    identity = _identity(source.path)
    manifest = None
    if os.path.isdir(store.parts):
        store.lock()  # refused while another run holds the output
        if not resume:
            raise BatchError(f"{store.parts!r} holds an interrupted run; give --resume to "
                             "finish it, or remove the folder to start over")
        manifest = store.load()
    if manifest is not None:
        changed = (f"input {source.path!r} changed since the interrupted run ({{}}); remove "
                   f"{store.parts!r} to start over")
        if manifest.get("input_size") != identity["input_size"]:
            raise BatchError(changed.format("size"))
        if manifest.get("format") != FORMAT:
            raise BatchError(f"{store.parts!r} was written by another version of dubtour; "
                             "remove it to start over")
        if manifest.get("input_sha256") != identity["input_sha256"]:
            raise BatchError(changed.format("content"))
        if manifest.get("output_format") != store.kind or \
                manifest.get("columns") != store.schema.names:  # pragma: no cover
            raise BatchError(f"{store.parts!r} was written for another output; remove it to "
                             "start over")
        if grid is not None and grid != manifest["grid"]:
            raise BatchError(f"grid: the interrupted run used grid={manifest['grid']}; resume "
                             "with the same grid, or remove the folder to start over")
        grid = manifest["grid"]
    else:
        grid = DEFAULT_GRID if grid is None else int(grid)
    # Connect (or start the threads) before any folder is made: a scheduler that cannot be
    # reached leaves nothing behind.
    executor = Dask(scheduler) if scheduler is not None else \
        Threads(workers or default_workers())
    try:
        if manifest is not None:
            store.manifest = manifest
            again = store.verify()
        else:
            again = []
            if store.locked:
                store.clear()  # killed before its first manifest: nothing kept
            else:
                folder = os.path.dirname(os.path.abspath(store.output))
                try:
                    os.makedirs(folder, exist_ok=True)
                except OSError as exc:
                    raise BatchError(_one_line(f"output {store.output!r}: cannot make its "
                                               f"folder {folder!r}: {exc.strerror or exc}")
                                     ) from None
                store.create()
            store.new(identity, grid)
        m = store.manifest
        resumed = m["rows"]
        bar = Progress(source.total, m["rows"], stream, progress, progress_interval,
                       errors=m["errors"])
        if again:
            which = (f"part {again[0]}, whose file is" if len(again) == 1 else
                     f"parts {', '.join(map(str, again))}, whose files are")
            bar.note(f"recomputing {which} not the one the manifest recorded (truncated, "
                     "changed or missing)")
        if not m["finished"]:
            size = chunk_size or auto_chunk_size(source.total)
            _solve_all(source, layout, store, size, executor, grid, bar)
        else:
            bar.close()
    finally:
        executor.close()
    store.assemble()
    return BatchSummary(store.output, m["rows"], m["errors"], list(m["examples"]), resumed,
                        time.monotonic() - t0)


def _work(source: Source, store: PartStore, chunk_size: int):
    """(part, first row, raw table) of every part still to write, in input order: the parts
    to do again, then the rest of the input in chunks."""
    again, index, row = store.todo()
    cursor = RowCursor(source.tables(chunk_size))
    for part, first, rows in again:
        cursor.skip_to(first)
        t = cursor.take(rows)
        if t is not None:
            yield part, first, t
    cursor.skip_to(row)
    while (t := cursor.take(chunk_size)) is not None:
        yield index, row, t
        index += 1
        row += t.num_rows


def _solve_all(source: Source, layout: Layout, store: PartStore, chunk_size: int, executor,
               grid: int, progress: Progress) -> None:
    m = store.manifest
    schema = store.schema
    work = _work(source, store, chunk_size)
    next_seq = next_write = 0  # the order of the work: input order
    pending: dict[int, tuple[Chunk, object]] = {}
    ready: dict[int, tuple[Chunk, pa.Table, list]] = {}
    warned: set[str] = set()
    exhausted = False
    window = 2 * executor.capacity
    try:
        while True:
            while not exhausted and len(pending) + len(ready) < window:
                try:
                    index, first, t = next(work)
                except StopIteration:
                    exhausted = True
                    break
                except (OSError, pa.ArrowException, UnicodeDecodeError, EOFError) as exc:
                    raise BatchError(_one_line(f"input {source.path!r}: read failed: {exc}")
                                     ) from None
                chunk = prepare(t, layout, schema, index, first)
                for col, value in chunk.degrees_like.items():
                    if col not in warned:
                        warned.add(col)
                        progress.note(f"{col} is read in radians, but it holds {value:g} "
                                      f"(more than a full turn): if its headings are degrees, "
                                      f"name the column {col}_deg")
                if chunk.solve.size == 0:
                    ready[next_seq] = (chunk, *finish(chunk, solve_payload(chunk.payload)))
                else:
                    pending[next_seq] = (chunk, executor.submit(index, chunk.payload, grid))
                next_seq += 1
            while next_write in ready:
                chunk, table, bad = ready.pop(next_write)
                store.write_part(chunk.index, chunk.first_row, table, bad)
                next_write += 1
                progress.update(table.num_rows, len(bad))
            if not pending:
                if exhausted:
                    break
                continue
            futures = {f: seq for seq, (_, f) in pending.items()}
            for f in executor.wait(list(futures)):
                seq = futures[f]
                chunk, _ = pending.pop(seq)
                try:
                    result = f.result()
                except Exception as exc:
                    raise BatchError(_one_line(
                        f"solving rows {chunk.first_row + 1:,}.. failed in a worker "
                        f"({type(exc).__name__}: {exc}); the rows done are kept, run "
                        "again with --resume")) from None
                ready[seq] = (chunk, *finish(chunk, result))
        m["finished"] = True
        store.save()
    finally:
        progress.close()
