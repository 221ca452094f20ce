"""Batch planning: many single-target tours from a file, in chunks, in parallel, resumable.

``dubtour batch INPUT --out OUTPUT`` (and :func:`run`) reads one touring problem a row from CSV,
JSON Lines or Parquet, checks every row, solves the valid rows with :func:`dubtour.solve_tours`
one call per chunk, and writes every input row back with its answer or its error. This module
knows files, columns, units of the columns, processes and clusters; it knows no geometry.

Columns
    ``start_x, start_y, start_heading, goal_x, goal_y, goal_heading, target_x, target_y, radius,
    approach, depart`` are required; ``words`` (a family such as ``ccc`` or a list such as
    ``LSL,RSR``) is optional, and an absent column or an empty cell means ``all``. Headings are
    in radians; ``start_heading_deg`` / ``goal_heading_deg`` instead mean degrees (converted
    here, at the edge; giving both spellings of one heading is refused). ``approach`` (la) and
    ``depart`` (lb) have no default: a silent 0 would hide a misspelt column. A required column
    that is absent, or a cell that is empty, not a number, not finite, a radius <= 0,
    approach + depart < 0 or an unknown word gives that row an ``error`` naming the column and
    the value; the other rows go on. A row where no tour exists with the allowed words gets
    ``no tour exists with words ...``.

Output
    Every input column, then ``heading`` (alpha*, radians), ``length``, ``legs_length``,
    ``inbound_word``, ``outbound_word``, ``optimum`` and ``error`` ("" where solved; the answer
    columns are null where not). Rows come out in input order. The format follows the suffix
    (``.parquet`` or ``.csv``). Parquet input columns are copied with their own types; CSV and
    JSON Lines carry no types, so there the problem columns are written as float64 (null where
    the cell was empty or not a number: the error quotes it) and every other column as text.

Crash safety and ``--resume``
    While the job runs, results go to a folder beside the output, ``OUTPUT.parts/``::

        OUTPUT.parts/_manifest.json        progress: parts and rows done, error count, the input's
                                           size and mtime, grid; replaced atomically
        OUTPUT.parts/part-00000000.parquet rows 0 .. k-1, then the next chunk, ... (or .csv,
        OUTPUT.parts/part-00000001.parquet each with its header)

    Each part is written to a dot-file, flushed to disk and renamed, so every ``part-*`` file is
    complete and readable (``pyarrow.dataset.dataset("OUTPUT.parts")`` reads them all, in input
    order); parts are written strictly in input order, then the manifest is replaced. When the
    last part is in, the parts are joined into OUTPUT (written to a temporary file and renamed)
    and the folder is removed. A run killed at any moment therefore leaves either the complete
    OUTPUT or a folder of complete parts. ``--resume`` reads the manifest, deletes any part past
    the manifest's count (written just before the kill) and any temporary file, skips the rows
    already done, and carries on with the next part number; so no row is lost and none written
    twice. It refuses if the input's size or modification time changed or the grid differs.

Parallelism
    Chunks are checked in this process and solved in worker processes (all cores by default,
    fewer for a small job: see ROWS_PER_WORKER), or on an existing Dask cluster with
    ``scheduler="tcp://host:8786"`` (the workers need dubtour installed). At most two chunks
    per worker are in flight or waiting to be written, so memory is bounded by the chunk size,
    not by the input size.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import csv
import gzip
import json
import math
import multiprocessing
import os
import shutil
import sys
import threading
import time
from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pcsv
import pyarrow.parquet as pq

from .atomic import atomic_path
from .errors import DubtourError
from .tour import solve_tours
from .validate import MAX_EXTENT, extent_message, extents
from .words import parse_words

PROBLEM_COLUMNS = ("start_x", "start_y", "start_heading", "goal_x", "goal_y", "goal_heading",
                   "target_x", "target_y", "radius", "approach", "depart")
"""The required columns, in the order of the problem's fields."""
HEADING_COLUMNS = ("start_heading", "goal_heading")
"""Heading columns; the same name with a ``_deg`` suffix means degrees."""
WORDS_COLUMN = "words"
RESULT_SCHEMA = pa.schema([
    ("heading", pa.float64()), ("length", pa.float64()), ("legs_length", pa.float64()),
    ("inbound_word", pa.string()), ("outbound_word", pa.string()), ("optimum", pa.string()),
    ("error", pa.string()),
])
"""Columns added to every input row."""
INPUT_FORMATS = {".csv": "csv", ".csv.gz": "csv", ".jsonl": "jsonl", ".ndjson": "jsonl",
                 ".jsonl.gz": "jsonl", ".ndjson.gz": "jsonl", ".parquet": "parquet",
                 ".pq": "parquet"}
OUTPUT_FORMATS = {".parquet": "parquet", ".csv": "csv"}
DEFAULT_CHUNK_SIZE = 2048
"""Rows a chunk. A chunk costs a few hundred bytes a row wherever it is held; each is written
and synced as a part of its own, which costs ~3 ms, so chunks much smaller than this spend a
noticeable share of the run on that (256: 13,500 tours/s against 17,500 for 10^5 problems)."""
DEFAULT_GRID = 128
MANIFEST = "_manifest.json"  # "_" and "." files are not data to pyarrow.dataset
_NOTE = "__dubtour_note__"  # a reader's per-row message (a JSON Lines line that is not JSON)
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                "NUMEXPR_NUM_THREADS", "VECLIB_MAXIMUM_THREADS")
_EXAMPLES = 5


class BatchError(DubtourError):
    """The batch job itself cannot run: unreadable input, bad options, an output in the way."""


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


def suffix_format(path: str, formats: dict[str, str], what: str) -> str:
    """The format named by ``path``'s suffix, or a :class:`BatchError` naming the choices."""
    name = os.path.basename(path).lower()
    for suffix in sorted(formats, key=len, reverse=True):
        if name.endswith(suffix):
            return formats[suffix]
    raise BatchError(f"{what} {path!r}: unknown suffix; expected one of {', '.join(formats)}")


# --------------------------------------------------------------------------------------------
# Readers: each yields pyarrow tables of raw input rows, never the whole file.


@dataclass
class _Source:
    path: str
    kind: str
    schema: pa.Schema
    """Raw columns as the reader yields them (CSV and JSON Lines: all text)."""
    total: int | None
    """Rows in the input (for progress; a CSV count is of lines, close enough)."""

    def tables(self, rows: int) -> Iterator[pa.Table]:
        if self.kind == "parquet":
            with pq.ParquetFile(self.path) as f:
                for b in f.iter_batches(batch_size=rows):
                    yield pa.Table.from_batches([b], schema=self.schema)
        elif self.kind == "csv":
            yield from _note_tables(_csv_records(self.path), self.schema, rows)
        else:
            names = [n for n in self.schema.names if n != _NOTE]
            records = ((None if obj is None else [_json_cell(obj.get(n)) for n in names], note)
                       for _, obj, note in _jsonl_rows(self.path))
            yield from _note_tables(records, self.schema, rows)


def _open_text(path: str, encoding: str = "utf-8"):
    # newline="" as the csv module wants it (a quoted field may hold a line break)
    return gzip.open(path, "rt", encoding=encoding, newline="") \
        if path.lower().endswith(".gz") else open(path, encoding=encoding, newline="")


def _csv_reader(f):
    return csv.reader(f, strict=True)


def _csv_header(path: str) -> list[str]:
    with _open_text(path, "utf-8-sig") as f:
        return next(_csv_reader(f), [])


def _csv_records(path: str) -> Iterator[tuple[list[str] | None, str]]:
    """(cells, note) for every non-blank data line; a line with the wrong number of fields
    (or a broken quote) is kept as a note, that row's error, and the rest go on."""
    with _open_text(path, "utf-8-sig") as f:
        reader = _csv_reader(f)
        header = next(reader, None)
        if header is None:
            return
        while True:
            try:
                row = next(reader)
            except StopIteration:
                return
            except csv.Error as exc:
                yield None, f"line {reader.line_num}: not valid CSV ({exc})"
                continue
            if not row:
                continue  # a blank line
            if len(row) != len(header):
                yield None, (f"line {reader.line_num}: {len(row)} fields, the header has "
                             f"{len(header)}")
                continue
            yield row, ""


def _note_tables(records: Iterator[tuple[list | None, str]], schema: pa.Schema,
                 rows: int) -> Iterator[pa.Table]:
    """Tables of ``rows`` text rows from (cells in schema order, note) records; a record
    without cells is a row of nulls carrying its note (the reader's message for that line)."""
    names = [n for n in schema.names if n != _NOTE]
    cols: list[list] = [[] for _ in names]
    notes: list[str] = []

    def flush():
        t = pa.table([pa.array(c, pa.string()) for c in cols] + [pa.array(notes, pa.string())],
                     names=names + [_NOTE])
        for c in cols:
            c.clear()
        notes.clear()
        return t

    for cells, note in records:
        for c, v in zip(cols, cells if cells is not None else [None] * len(names),
                        strict=True):
            c.append(v)
        notes.append(note)
        if len(notes) >= rows:
            yield flush()
    if notes:
        yield flush()


def _count_lines(path: str) -> int:
    opener = gzip.open if path.lower().endswith(".gz") else open
    n, last = 0, b"\n"
    with opener(path, "rb") as f:
        while block := f.read(1 << 22):
            n += block.count(b"\n")
            last = block[-1:]
    return n + (last != b"\n")


def _json_cell(value) -> str | None:
    if value is None:
        return None
    if isinstance(value, str):
        return value
    if isinstance(value, float):
        return repr(value)  # round-trips, and NaN/Infinity read back as non-finite numbers
    return json.dumps(value)


def _jsonl_rows(path: str) -> Iterator[tuple[int, dict | None, str]]:
    """(line number, object or None, note) for every non-blank line."""
    with _open_text(path) as f:
        for number, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                obj = json.loads(line)
            except ValueError as exc:
                yield number, None, f"line {number}: not valid JSON ({exc})"
                continue
            if not isinstance(obj, dict):
                yield number, None, (f"line {number}: expected a JSON object, got "
                                     f"{type(obj).__name__}")
                continue
            yield number, obj, ""


def open_source(path: str) -> _Source:
    """Open an input file (format from its suffix) and read only its header or schema."""
    kind = suffix_format(path, INPUT_FORMATS, "input")
    if not os.path.isfile(path):
        raise BatchError(f"input {path!r}: no such file")
    try:
        if kind == "parquet":
            with pq.ParquetFile(path) as f:
                return _Source(path, kind, f.schema_arrow, f.metadata.num_rows)
        if kind == "csv":
            names = _csv_header(path)
            if not names:
                raise BatchError(f"input {path!r}: empty, no header line")
            schema = pa.schema([(n, pa.string()) for n in names] + [(_NOTE, pa.string())])
            return _Source(path, kind, schema, max(_count_lines(path) - 1, 0))
        keys: dict[str, None] = {}
        total = 0
        for _, obj, _ in _jsonl_rows(path):
            total += 1
            if obj is not None:
                keys.update(dict.fromkeys(obj))
        schema = pa.schema([(n, pa.string()) for n in keys] + [(_NOTE, pa.string())])
        return _Source(path, kind, schema, total)
    except (OSError, pa.ArrowException, UnicodeDecodeError, EOFError, csv.Error) as exc:
        raise BatchError(f"input {path!r}: cannot read it as {kind}: {exc}") from None


# --------------------------------------------------------------------------------------------
# Columns: which input column feeds which field, and how rows are checked.


@dataclass(frozen=True)
class _Layout:
    names: tuple[str, ...]
    """Input columns written to the output (the reader's note column left out)."""
    sources: dict[str, tuple[str | None, float]]
    """Problem field -> (input column or None when absent, factor to radians or 1)."""
    words: str | None
    text: bool
    """Raw problem columns are text to be parsed (CSV, JSON Lines)."""

    @classmethod
    def of(cls, source: _Source) -> _Layout:
        names = tuple(n for n in source.schema.names if n != _NOTE)
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise BatchError(f"input {source.path!r}: duplicate column names "
                             f"{', '.join(map(repr, dupes))}")
        clash = [n for n in RESULT_SCHEMA.names if n in names]
        if clash:
            raise BatchError(f"input {source.path!r}: column {clash[0]!r} has the name of an "
                             "output column; rename it")
        sources: dict[str, tuple[str | None, float]] = {}
        for f in PROBLEM_COLUMNS:
            if f in HEADING_COLUMNS and f + "_deg" in names:
                if f in names:
                    raise BatchError(f"input {source.path!r}: both {f!r} (radians) and "
                                     f"{f + '_deg'!r} (degrees) are given; keep one")
                sources[f] = (f + "_deg", math.pi / 180)
            else:
                sources[f] = (f if f in names else None, 1.0)
        words = WORDS_COLUMN if WORDS_COLUMN in names else None
        return cls(names, sources, words, source.kind != "parquet")

    def output_schema(self, source: _Source) -> pa.Schema:
        problem = {c for c, _ in self.sources.values() if c is not None}
        fields = []
        for n in self.names:
            if self.text and n in problem:
                fields.append(pa.field(n, pa.float64()))
            else:
                fields.append(source.schema.field(n))
        return pa.schema(fields + list(RESULT_SCHEMA))


def _numbers(column: pa.ChunkedArray) -> tuple[np.ndarray, np.ndarray, dict[int, str]]:
    """Float values (NaN where missing or bad), a missing mask and {row: text} of bad cells."""
    col = column.combine_chunks() if isinstance(column, pa.ChunkedArray) else column
    if pa.types.is_string(col.type) or pa.types.is_large_string(col.type):
        col = pc.utf8_trim_whitespace(col)
        col = pc.if_else(pc.equal(col, ""), pa.scalar(None, col.type), col)
    missing = col.is_null().to_numpy(zero_copy_only=False)
    bad: dict[int, str] = {}
    try:
        values = pc.cast(col, pa.float64()).to_numpy(zero_copy_only=False)
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
        values = np.full(len(col), np.nan)
        for i, v in enumerate(col.to_pylist()):
            if v is None:
                continue
            try:
                if isinstance(v, bool):
                    raise TypeError
                values[i] = float(v)
            except (TypeError, ValueError):
                bad[i] = v
    values = np.asarray(values, dtype=float).copy()
    values[missing] = np.nan
    return values, missing, bad


@dataclass
class _Chunk:
    index: int
    first_row: int
    table: pa.Table
    """The input columns as they will be written."""
    errors: list[str]
    solve: np.ndarray
    """Indices of the rows to solve."""
    words_text: list[str]
    payload: dict


def _prepare(raw: pa.Table, layout: _Layout, schema: pa.Schema, index: int,
             first_row: int) -> _Chunk:
    """Parse and check one chunk of raw rows: the table to write, per-row errors, the payload."""
    n = raw.num_rows
    # what is wrong with each row, for the (few) rows with something wrong
    problems: defaultdict[int, list[str]] = defaultdict(list)
    notes: dict[int, str] = {}
    if _NOTE in raw.column_names:
        notes = {i: v for i, v in enumerate(raw.column(_NOTE).to_pylist()) if v}
    written = {n_: raw.column(n_) for n_ in layout.names}
    values: dict[str, np.ndarray] = {}
    for f, (col, factor) in layout.sources.items():
        if col is None:
            values[f] = np.full(n, np.nan)
            label = f"{f} (or {f}_deg)" if f in HEADING_COLUMNS else f
            for i in range(n):
                problems[i].append(f"{label}: missing column")
            continue
        v, missing, bad = _numbers(raw.column(col))
        unknown = missing.copy()
        unknown[list(bad)] = True
        if layout.text:
            written[col] = pa.array(v, pa.float64(), mask=unknown)
        for i in np.flatnonzero(missing):
            problems[i].append(f"{col}: missing value")
        for i, text in bad.items():
            problems[i].append(f"{col}: not a number: {text!r}")
        for i in np.flatnonzero(~unknown & ~np.isfinite(v)):
            problems[i].append(f"{col}: not finite: {float(v[i])!r}")
        values[f] = v * factor
    r = values["radius"]
    for i in np.flatnonzero(np.isfinite(r) & (r <= 0)):
        problems[i].append(f"{layout.sources['radius'][0]}: must be positive, got {float(r[i])!r}")
    la, lb = values["approach"], values["depart"]
    lever = np.maximum(np.abs(la), np.abs(lb))
    far, radii = extents(r, *(values[f] for f in ("start_x", "start_y", "goal_x", "goal_y")),
                         np.abs(values["target_x"]) + lever, np.abs(values["target_y"]) + lever)
    for i in np.flatnonzero(np.isfinite(r) & (r > 0) & ((far > MAX_EXTENT)
                                                         | (radii > MAX_EXTENT))):
        problems[i].append(extent_message(float(far[i]), float(radii[i])))
    for i in np.flatnonzero(np.isfinite(la) & np.isfinite(lb) & (la + lb < 0)):
        problems[i].append(
            f"approach + depart: the constraint segment length must be >= 0, got "
            f"{float(la[i])!r} + {float(lb[i])!r} = {float(la[i] + lb[i])!r}")

    # Words: one parse per distinct selection in the chunk.
    if layout.words is None:
        texts = ["all"] * n
    else:
        col = raw.column(layout.words)
        if not (pa.types.is_string(col.type) or pa.types.is_large_string(col.type)):
            col = pc.cast(col, pa.string())
        texts = [("all" if t is None or not t.strip() else t.strip()) for t in col.to_pylist()]
    table: list[str] = []  # canonical selections, as "LSL,RSR" (a tuple would read as N rows)
    where: dict[str, int | str] = {}
    word_index = np.zeros(n, dtype=np.int64)
    for i, t in enumerate(texts):
        k = where.get(t)
        if k is None:
            try:
                table.append(",".join(parse_words(t)))
                k = len(table) - 1
            except DubtourError as exc:
                k = f"{layout.words}: {str(exc).removeprefix('words: ')}"
            where[t] = k
        if isinstance(k, str):
            problems[i].append(k)
        else:
            word_index[i] = k
    for i, note in notes.items():
        problems[i] = [note]  # the line could not be read: nothing else to say about it

    errors = [""] * n
    for i, p in problems.items():
        errors[i] = "; ".join(p)
    bad_rows = np.zeros(n, dtype=bool)
    bad_rows[list(problems)] = True
    solve = np.flatnonzero(~bad_rows)
    payload = {
        "start": np.stack([values[c][solve] for c in PROBLEM_COLUMNS[0:3]], axis=1),
        "goal": np.stack([values[c][solve] for c in PROBLEM_COLUMNS[3:6]], axis=1),
        "target": np.stack([values[c][solve] for c in PROBLEM_COLUMNS[6:8]], axis=1),
        "radius": values["radius"][solve],
        "approach": la[solve],
        "depart": lb[solve],
        "words": table,
        "word_index": word_index[solve],
    }
    out = pa.table([written[c] for c in layout.names],
                   schema=pa.schema([schema.field(c) for c in layout.names]))
    return _Chunk(index, first_row, out, errors, solve, texts, payload)


# --------------------------------------------------------------------------------------------
# The work one chunk costs: runs in a worker process or on a Dask worker.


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


def _finish(chunk: _Chunk, result: dict) -> tuple[pa.Table, list[tuple[int, str]]]:
    """The chunk's output table, and its (row, error) pairs."""
    n = chunk.table.num_rows
    errors = list(chunk.errors)
    failed = result.get("failed", {})
    good = np.isfinite(np.asarray(result["length"], dtype=float))  # per solved position
    good[list(failed)] = False
    for pos in np.flatnonzero(~good):
        row = int(chunk.solve[pos])
        errors[row] = failed.get(int(pos)) or (
            f"no tour exists with words {chunk.words_text[row]} at any heading")
    ok = chunk.solve[good]
    solved = np.zeros(n, dtype=bool)
    solved[ok] = True
    arrays = []
    for k in ("heading", "length", "legs_length"):
        col = np.full(n, np.nan)
        col[ok] = np.asarray(result[k])[good]
        arrays.append(pa.array(col, pa.float64(), mask=~solved))
    for k in ("inbound_word", "outbound_word", "optimum"):
        # each column has a handful of distinct strings: build it from their indices
        names, index = np.unique(np.asarray(result[k])[good], return_inverse=True)
        codes = np.full(n, -1, dtype=np.int32)
        codes[ok] = index
        arrays.append(pc.take(pa.array(names.tolist(), pa.string()),
                              pa.array(codes, mask=codes < 0)))
    arrays.append(pa.array(errors, pa.string()))
    table = chunk.table
    for f, a in zip(RESULT_SCHEMA, arrays, strict=True):
        table = table.append_column(f, a)
    bad = [(chunk.first_row + i, e) for i, e in enumerate(errors) if e]
    return table, bad


# --------------------------------------------------------------------------------------------
# Executors: where chunks are solved.


def _watch_parent(parent: int) -> None:
    # A worker whose parent was killed (kill -9) exits instead of lingering.
    def watch():
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


class _Inline:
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


class _Local:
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


class _Dask:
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
def _single_threaded_children():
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


# --------------------------------------------------------------------------------------------
# The output store: parts, manifest, the final file.


def _fsync(path: str) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class _Store:
    def __init__(self, output: str, kind: str, schema: pa.Schema):
        self.output = output
        self.kind = kind
        self.schema = schema
        self.parts = output + ".parts"
        self.ext = "parquet" if kind == "parquet" else "csv"
        self.manifest: dict = {}

    def part(self, index: int) -> str:
        return os.path.join(self.parts, f"part-{index:08d}.{self.ext}")

    def save(self) -> None:
        path = os.path.join(self.parts, MANIFEST)
        with atomic_path(path) as tmp:
            with open(tmp, "w", encoding="utf-8") as f:
                json.dump(self.manifest, f, indent=1)
                f.flush()
                os.fsync(f.fileno())

    def load(self) -> dict | None:
        try:
            with open(os.path.join(self.parts, MANIFEST), encoding="utf-8") as f:
                return json.load(f)
        except FileNotFoundError:
            return None
        except ValueError as exc:  # pragma: no cover - the manifest is replaced atomically
            raise BatchError(f"{self.parts}: unreadable manifest ({exc}); remove the folder "
                             "to start over") from None

    def clean(self, parts_done: int) -> None:
        """Remove temporary files and any part past the manifest's count."""
        for name in os.listdir(self.parts):
            path = os.path.join(self.parts, name)
            if name.startswith("."):
                os.unlink(path)
            elif name.startswith("part-"):
                try:
                    index = int(name.split("-")[1].split(".")[0])
                except ValueError:
                    continue
                if index >= parts_done:
                    os.unlink(path)

    def write_part(self, index: int, table: pa.Table) -> None:
        final = self.part(index)
        tmp = os.path.join(self.parts, "." + os.path.basename(final) + ".tmp")
        table = table.cast(self.schema)
        if self.kind == "parquet":
            pq.write_table(table, tmp)
        else:
            pcsv.write_csv(table, tmp)
        _fsync(tmp)
        os.replace(tmp, final)

    def header(self) -> bytes:
        sink = pa.BufferOutputStream()
        pcsv.write_csv(self.schema.empty_table(), sink)
        return sink.getvalue().to_pybytes()

    def assemble(self, parts: int) -> None:
        """Join the parts into the output (atomically), then remove the folder."""
        with atomic_path(self.output) as tmp:
            if self.kind == "parquet":
                group, rows = [], 0
                with pq.ParquetWriter(tmp, self.schema) as w:
                    for i in range(parts):
                        t = pq.read_table(self.part(i), schema=self.schema)
                        group.append(t)
                        rows += t.num_rows
                        if rows >= 65536:
                            w.write_table(pa.concat_tables(group), row_group_size=rows)
                            group, rows = [], 0
                    if group:
                        w.write_table(pa.concat_tables(group), row_group_size=max(rows, 1))
            else:
                header = self.header()
                with open(tmp, "wb") as out:
                    out.write(header)
                    for i in range(parts):
                        with open(self.part(i), "rb") as f:
                            data = f.read()
                        if not data.startswith(header):  # pragma: no cover - we wrote it
                            raise BatchError(f"{self.part(i)}: unexpected header")
                        out.write(data[len(header):])
            _fsync(tmp)
        shutil.rmtree(self.parts)


def _count_errors(output: str, kind: str) -> int:
    if kind == "parquet":
        col = pq.read_table(output, columns=["error"]).column("error")
    else:
        opts = pcsv.ConvertOptions(include_columns=["error"],
                                   column_types={"error": pa.string()},
                                   strings_can_be_null=False)
        col = pcsv.read_csv(output, convert_options=opts).column("error")
    return int(pc.sum(pc.not_equal(pc.fill_null(col, ""), "")).as_py() or 0)


# --------------------------------------------------------------------------------------------
# Progress.


class _Progress:
    """tqdm on a terminal; otherwise a plain line at most every ``interval`` seconds."""

    def __init__(self, total: int | None, initial: int, stream, bar: bool | None,
                 interval: float = 5.0):
        self.total, self.initial, self.n, self.errors = total, initial, initial, 0
        self.stream, self.interval = stream, interval
        self.t0 = self.last = time.monotonic()
        self.bar = None
        if bar is None:
            bar = hasattr(stream, "isatty") and stream.isatty()
        if bar:
            try:
                from tqdm import tqdm
            except ImportError:
                pass
            else:
                self.bar = tqdm(total=total, initial=initial, unit=" rows", file=stream,
                                dynamic_ncols=True, smoothing=0.1, desc="dubtour batch")

    def update(self, rows: int, errors: int) -> None:
        self.n += rows
        self.errors += errors
        if self.bar is not None:
            self.bar.update(rows)
            if self.errors:
                self.bar.set_postfix(errors=self.errors, refresh=False)
            return
        now = time.monotonic()
        if now - self.last >= self.interval:
            self.last = now
            self.line()

    def note(self, text: str) -> None:
        """A one-off message beside the progress (tqdm's write keeps the bar intact)."""
        if self.bar is not None:
            self.bar.write(f"dubtour batch: {text}", file=self.stream)
        else:
            print(f"dubtour batch: {text}", file=self.stream, flush=True)

    def line(self) -> None:
        elapsed = max(time.monotonic() - self.t0, 1e-9)
        rate = (self.n - self.initial) / elapsed
        text = f"dubtour batch: {self.n:,}"
        if self.total:
            text += f"/{self.total:,} rows ({100 * self.n / self.total:.1f}%)"
        else:
            text += " rows"
        text += f", {rate:,.0f} rows/s"
        if self.total and rate > 0:
            left = max(self.total - self.n, 0) / rate
            text += f", ETA {time.strftime('%H:%M:%S', time.gmtime(left))}"
        if self.errors:
            text += f", {self.errors:,} errors"
        print(text, file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        else:
            self.line()


# --------------------------------------------------------------------------------------------
# The job.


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

    ``workers``: local processes (default: every core, but at most one per ROWS_PER_WORKER rows
    left; 1 solves in this process).
    ``scheduler``: a Dask scheduler address instead. ``progress``: a bar (True), plain lines
    (False) or a bar only when ``stream`` (default stderr) is a terminal (None).
    Raises :class:`BatchError` when the job cannot run; bad rows are reported in the output.
    Local workers are started with the ``spawn`` method (safe beside threads), so a script
    that calls ``run`` with more than one worker needs the ``if __name__ == "__main__":``
    guard.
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
    layout = _Layout.of(source)
    schema = layout.output_schema(source)
    if kind == "csv":
        nested = [f.name for f in schema if pa.types.is_nested(f.type)]
        if nested:
            raise BatchError(f"output {output!r}: column {nested[0]!r} is nested and cannot be "
                             "written to CSV; write Parquet")
    store = _Store(output, kind, schema)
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
        errors = _count_errors(output, kind)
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
                   scheduler, grid, _Progress(source.total, resumed, stream, progress,
                                              progress_interval))
    store.assemble(m["parts"])
    return BatchSummary(output, m["rows"], m["errors"], list(m["examples"]), resumed,
                        time.monotonic() - t0)


#: Rows below which one more worker process is not worth starting: a worker takes about a
#: second of CPU to start (an interpreter, NumPy, Arrow, loading the compiled solver), which is
#: what one core spends on ~15,000 tours.
ROWS_PER_WORKER = 16_384


def _default_workers(total: int | None, done: int) -> int:
    """Every core, but no more workers than the rows left keep busy (a small job runs here,
    in this process)."""
    cores = len(os.sched_getaffinity(0))
    if total is None:
        return cores
    return max(1, min(cores, (total - done) // ROWS_PER_WORKER))


def _solve_all(source: _Source, layout: _Layout, schema: pa.Schema, store: _Store,
               chunk_size: int, workers: int | None, scheduler: str | None, grid: int,
               progress: _Progress) -> None:
    m = store.manifest
    raw = _rechunk(source.tables(chunk_size), chunk_size, skip=m["rows"])
    next_index, next_row, next_write = m["parts"], m["rows"], m["parts"]
    pending: dict[int, tuple[_Chunk, object]] = {}
    ready: dict[int, tuple[pa.Table, list]] = {}
    exhausted = False
    if scheduler is not None:
        executor = _Dask(scheduler)
    else:
        n = workers or _default_workers(source.total, m["rows"])
        executor = _Inline() if n == 1 else _Local(n)
    window = 2 * executor.capacity
    try:
        with _single_threaded_children():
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
                    chunk = _prepare(t, layout, schema, next_index, next_row)
                    next_index += 1
                    next_row += t.num_rows
                    if chunk.solve.size == 0:
                        ready[chunk.index] = _finish(chunk, solve_payload(chunk.payload))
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
                    ready[i] = _finish(chunk, result)
        m["finished"] = True
        store.save()
    finally:
        executor.close()
        progress.close()


def _rechunk(tables: Iterator[pa.Table], size: int, skip: int = 0) -> Iterator[pa.Table]:
    """Tables of exactly ``size`` rows (the last one shorter), after skipping ``skip`` rows."""
    buf: list[pa.Table] = []
    have = 0
    for t in tables:
        if skip:
            if t.num_rows <= skip:
                skip -= t.num_rows
                continue
            t, skip = t.slice(skip), 0
        buf.append(t)
        have += t.num_rows
        while have >= size:
            whole = pa.concat_tables(buf)
            yield whole.slice(0, size).combine_chunks()
            rest = whole.slice(size)
            buf, have = ([rest] if rest.num_rows else []), rest.num_rows
    if have:
        yield pa.concat_tables(buf).combine_chunks()
