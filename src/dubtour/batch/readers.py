"""Readers: each yields pyarrow tables of raw input rows, never the whole file."""

from __future__ import annotations

import csv
import gzip
import json
import os
from collections.abc import Iterator
from dataclasses import dataclass

import pyarrow as pa
import pyarrow.parquet as pq

from .columns import NOTE as _NOTE
from .errors import BatchError

INPUT_FORMATS = {".csv": "csv", ".csv.gz": "csv", ".jsonl": "jsonl", ".ndjson": "jsonl",
                 ".jsonl.gz": "jsonl", ".ndjson.gz": "jsonl", ".parquet": "parquet",
                 ".pq": "parquet"}


def suffix_format(path: str, formats: dict[str, str], what: str) -> str:
    """The format named by ``path``'s suffix, or a :class:`BatchError` naming the choices."""
    name = os.path.basename(path).lower()
    for suffix in sorted(formats, key=len, reverse=True):
        if name.endswith(suffix):
            return formats[suffix]
    raise BatchError(f"{what} {path!r}: unknown suffix; expected one of {', '.join(formats)}")


@dataclass
class Source:
    path: str
    kind: str
    schema: pa.Schema
    """Raw columns as the reader yields them (CSV and JSON Lines: all text)."""
    total: int | None
    """Rows in the input (for progress; a CSV count is of lines, close enough)."""

    def tables(self, rows: int) -> Iterator[pa.Table]:
        if self.kind == "parquet":
            # one thread: pyarrow's pool decodes a chunk no sooner here, and its threads cost
            # ~0.8 us of CPU a row that the solver threads would have had
            with pq.ParquetFile(self.path) as f:
                for b in f.iter_batches(batch_size=rows, use_threads=False):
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


class _Lines:
    """The physical lines of a text file with their numbers, and a way to read some again."""

    def __init__(self, f):
        self.f = f
        self.number = 0  # of the last line handed out
        self.again: list[str] = []
        self.taken: list[str] = []  # the lines handed out for the record being read

    def __iter__(self):
        return self

    def __next__(self) -> str:
        line = self.again.pop() if self.again else next(self.f)
        self.number += 1
        self.taken.append(line)
        return line

    def unread(self, lines: list[str]) -> None:
        self.again.extend(reversed(lines))
        self.number -= len(lines)


def _csv_records(path: str) -> Iterator[tuple[list[str] | None, str]]:
    """(cells, note) for every non-blank data line; a line with the wrong number of fields
    (or a broken quote) is kept as a note, that row's error, and the rest go on.

    A quoted field may hold line breaks, so a quote that never closes would read every later
    line into one field: when a record that spans lines is not valid (the wrong number of
    fields, or the end of the file inside its quote), only its first line is that row's error
    and reading starts again on the line after it.
    """
    with _open_text(path, "utf-8-sig") as f:
        lines = _Lines(f)
        reader = _csv_reader(lines)
        header = next(reader, None)
        if header is None:
            return
        while True:
            lines.taken = []
            first = lines.number + 1
            try:
                row = next(reader)
                problem = None if not row or len(row) == len(header) else (
                    f"{len(row)} fields, the header has {len(header)}")
            except StopIteration:
                return
            except csv.Error as exc:
                row, problem = None, f"not valid CSV ({exc})"
            if problem is not None and len(lines.taken) > 1:
                # a record over several lines that is not valid: an unterminated quote took
                # the lines after its own; they are rows of their own
                lines.unread(lines.taken[1:])
                reader = _csv_reader(lines)
                problem = "not valid CSV (a quote that is not closed on its line)"
            if problem is not None:
                yield None, f"line {first}: {problem}"
            elif row:  # not a blank line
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


def open_source(path: str) -> Source:
    """Open an input file (format from its suffix) and read only its header or schema."""
    kind = suffix_format(path, INPUT_FORMATS, "input")
    if not os.path.isfile(path):
        raise BatchError(f"input {path!r}: no such file")
    try:
        if kind == "parquet":
            with pq.ParquetFile(path) as f:
                return Source(path, kind, f.schema_arrow, f.metadata.num_rows)
        if kind == "csv":
            names = _csv_header(path)
            if not names:
                raise BatchError(f"input {path!r}: empty, no header line")
            schema = pa.schema([(n, pa.string()) for n in names] + [(_NOTE, pa.string())])
            return Source(path, kind, schema, max(_count_lines(path) - 1, 0))
        keys: dict[str, None] = {}
        total = 0
        for _, obj, _ in _jsonl_rows(path):
            total += 1
            if obj is not None:
                keys.update(dict.fromkeys(obj))
        schema = pa.schema([(n, pa.string()) for n in keys] + [(_NOTE, pa.string())])
        return Source(path, kind, schema, total)
    except (OSError, pa.ArrowException, UnicodeDecodeError, EOFError, csv.Error) as exc:
        raise BatchError(f"input {path!r}: cannot read it as {kind}: {exc}") from None



class RowCursor:
    """Input rows in order from a stream of tables: skip to a row, take the next ``n``."""

    def __init__(self, tables: Iterator[pa.Table]):
        self.tables = iter(tables)
        self.buf: list[pa.Table] = []
        self.have = 0
        self.row = 0
        """Input row number of the first row not yet taken or skipped."""

    def _fill(self, n: int) -> None:
        while self.have < n:
            t = next(self.tables, None)
            if t is None:
                return
            if t.num_rows:
                self.buf.append(t)
                self.have += t.num_rows

    def skip_to(self, row: int) -> None:
        while self.row < row:
            self._fill(1)
            if not self.buf:
                return
            t, need = self.buf[0], row - self.row
            if t.num_rows <= need:
                self.buf.pop(0)
                step = t.num_rows
            else:
                self.buf[0] = t.slice(need)
                step = need
            self.have -= step
            self.row += step

    def take(self, n: int) -> pa.Table | None:
        """The next ``n`` rows (fewer at the end of the input), or None after the last."""
        self._fill(n)
        if not self.have:
            return None
        whole = pa.concat_tables(self.buf)
        out, rest = whole.slice(0, n).combine_chunks(), whole.slice(n)
        self.buf, self.have = ([rest] if rest.num_rows else []), rest.num_rows
        self.row += out.num_rows
        return out
