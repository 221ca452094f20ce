"""Row checks: which input column feeds which field, every row checked, per-row errors.

A chunk of raw rows becomes the table to write, one error text a row ("" where the row is
fine) and the payload of the rows to solve; the solver's answers then become the chunk's
output table (:func:`finish`).
"""

from __future__ import annotations

import difflib
import hashlib
import math
from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from ..errors import DubtourError
from ..tour import CODED
from ..validate import MAX_EXTENT, MAX_HEADING, extent_message, extents, heading_bound_text
from ..words import parse_words
from .columns import HEADING_COLUMNS, PROBLEM_COLUMNS, RESULT_SCHEMA, WORDS_COLUMN
from .columns import NOTE as _NOTE
from .errors import BatchError
from .readers import Source

DEGREES_LIKE = 2 * math.pi + 1e-9
"""A radians heading beyond this (and within MAX_HEADING) is more than a full turn: a sign
that the column holds degrees."""


def heading_error(column: str, value: float, factor: float) -> str:
    """The error text for a heading beyond MAX_HEADING, in the column's own unit."""
    unit = "rad" if factor == 1.0 else "deg"
    return f"{column}: {heading_bound_text(value, unit)}"


def _missing_text(field: str, unused: list[str]) -> str:
    """'field' (did you mean 'x'?) for a required column that is not in the input."""
    wanted = [field, field + "_deg"] if field in HEADING_COLUMNS else [field]
    lower = {n.lower(): n for n in unused}
    for w in wanted:
        close = difflib.get_close_matches(w, list(lower), n=1, cutoff=0.75)
        if close:
            return f"{field!r} (did you mean {lower[close[0]]!r}?)"
    return f"{field!r}" + (f" (or {field + '_deg'!r} in degrees)" if field in HEADING_COLUMNS
                           else "")


@dataclass(frozen=True)
class Layout:
    names: tuple[str, ...]
    """Input columns written to the output (the reader's note column left out)."""
    sources: dict[str, tuple[str, float]]
    """Problem field -> (input column, factor to radians or 1)."""
    words: str | None
    text: bool
    """Raw problem columns are text to be parsed (CSV, JSON Lines)."""

    @classmethod
    def of(cls, source: Source) -> Layout:
        names = tuple(n for n in source.schema.names if n != _NOTE)
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise BatchError(f"input {source.path!r}: duplicate column names "
                             f"{', '.join(map(repr, dupes))}")
        clash = [n for n in RESULT_SCHEMA.names if n in names]
        if clash:
            raise BatchError(f"input {source.path!r}: column {clash[0]!r} has the name of an "
                             "output column; rename it")
        sources: dict[str, tuple[str, float]] = {}
        missing = []
        for f in PROBLEM_COLUMNS:
            if f in HEADING_COLUMNS and f + "_deg" in names:
                if f in names:
                    raise BatchError(f"input {source.path!r}: both {f!r} (radians) and "
                                     f"{f + '_deg'!r} (degrees) are given; keep one")
                sources[f] = (f + "_deg", math.pi / 180)
            elif f in names:
                sources[f] = (f, 1.0)
            else:
                missing.append(f)
        if missing:
            # a misspelt column would otherwise be an error on every row: refuse the job
            used = {c for c, _ in sources.values()} | {WORDS_COLUMN}
            unused = [n for n in names if n not in used]
            listed = ", ".join(_missing_text(f, unused) for f in missing)
            raise BatchError(f"input {source.path!r}: no column {listed}; the required "
                             f"columns are {', '.join(PROBLEM_COLUMNS)}")
        words = WORDS_COLUMN if WORDS_COLUMN in names else None
        return cls(names, sources, words, source.kind != "parquet")

    def output_schema(self, source: Source) -> pa.Schema:
        problem = {c for c, _ in self.sources.values()}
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
class Chunk:
    index: int
    first_row: int
    table: pa.Table
    """The input columns as they will be written."""
    errors: list[str]
    solve: np.ndarray
    """Indices of the rows to solve."""
    words_text: list[str]
    payload: dict
    degrees_like: dict[str, float]
    """Radians heading column -> the largest |value| in the chunk beyond a full turn."""


def prepare(raw: pa.Table, layout: Layout, schema: pa.Schema, index: int,
             first_row: int) -> Chunk:
    """Parse and check one chunk of raw rows: the table to write, per-row errors, the payload."""
    n = raw.num_rows
    # what is wrong with each row, for the (few) rows with something wrong
    problems: defaultdict[int, list[str]] = defaultdict(list)
    notes: dict[int, str] = {}
    if _NOTE in raw.column_names:
        notes = {i: v for i, v in enumerate(raw.column(_NOTE).to_pylist()) if v}
    written = {n_: raw.column(n_) for n_ in layout.names}
    values: dict[str, np.ndarray] = {}
    degrees_like: dict[str, float] = {}
    for f, (col, factor) in layout.sources.items():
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
        if f in HEADING_COLUMNS:
            with np.errstate(invalid="ignore"):
                size = np.abs(values[f])
            for i in np.flatnonzero(size > MAX_HEADING):
                problems[i].append(heading_error(col, float(v[i]), factor))
            turns = size[(size > DEGREES_LIKE) & (size <= MAX_HEADING)]
            if factor == 1.0 and turns.size:
                degrees_like[col] = float(turns.max())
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

    # Words: one parse per distinct selection in the chunk (without a words column, "all"
    # on every row, parsed once).
    if layout.words is None:
        texts = ["all"] * n
        table: list[str] = [",".join(parse_words("all"))]
        word_index = np.zeros(n, dtype=np.int64)
    else:
        col = raw.column(layout.words)
        if not (pa.types.is_string(col.type) or pa.types.is_large_string(col.type)):
            col = pc.cast(col, pa.string())
        texts = [("all" if t is None or not t.strip() else t.strip()) for t in col.to_pylist()]
        table, word_index = _word_selections(texts, layout.words, problems)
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
    return Chunk(index, first_row, out, errors, solve, texts, payload, degrees_like)



def _word_selections(texts: list[str], column: str, problems) -> tuple[list[str], np.ndarray]:
    """The canonical selections (as "LSL,RSR": a tuple would read as N rows) of a chunk's words
    column, and each row's index into them; a row whose selection does not parse gets its
    error in ``problems``."""
    table: list[str] = []
    where: dict[str, int | str] = {}
    word_index = np.zeros(len(texts), dtype=np.int64)
    for i, t in enumerate(texts):
        k = where.get(t)
        if k is None:
            try:
                table.append(",".join(parse_words(t)))
                k = len(table) - 1
            except DubtourError as exc:
                k = f"{column}: {str(exc).removeprefix('words: ')}"
            where[t] = k
        if isinstance(k, str):
            problems[i].append(k)
        else:
            word_index[i] = k
    return table, word_index


def finish(chunk: Chunk, result: dict) -> tuple[pa.Table, list[tuple[int, str]]]:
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
    for f in RESULT_SCHEMA:
        k = f.name
        if k == "error":
            arrays.append(pa.array(errors, pa.string()))
        elif pa.types.is_floating(f.type):
            col = np.full(n, np.nan)
            col[ok] = np.asarray(result[k])[good]
            arrays.append(pa.array(col, pa.float64(), mask=~solved))
        else:
            # the solver gives these as indices into a handful of names (CODED)
            codes = np.full(n, -1, dtype=np.int32)
            codes[ok] = np.asarray(result[k])[good]
            arrays.append(pc.take(pa.array(CODED[k], pa.string()),
                                  pa.array(codes, mask=codes < 0)))
    table = chunk.table
    for f, a in zip(RESULT_SCHEMA, arrays, strict=True):
        table = table.append_column(f, a)
    bad = [(chunk.first_row + i, e) for i, e in enumerate(errors) if e]
    return table, bad


def problem_digest(tables: Iterator[pa.Table], layout: Layout) -> tuple[str, int]:
    """sha256 of the problem columns and the words, as numbers, in row order; and the rows.

    The same for the input and for an output written from it (whatever the formats), so
    that an output can be told to be of this input's problems.
    """
    numbers, words, rows = hashlib.sha256(), hashlib.sha256(), 0
    for t in tables:
        rows += t.num_rows
        cols = [_numbers(t.column(col))[0] for col, _ in layout.sources.values()]
        v = np.column_stack(cols) if cols else np.zeros((t.num_rows, 0))
        numbers.update(np.where(np.isnan(v), np.nan, v).astype("<f8").tobytes())  # by row
        if layout.words is not None:
            w = t.column(layout.words)
            if not (pa.types.is_string(w.type) or pa.types.is_large_string(w.type)):
                w = pc.cast(w, pa.string())
            words.update("".join((x or "").strip() + "\x1f" for x in w.to_pylist()).encode())
    return hashlib.sha256(numbers.digest() + words.digest()).hexdigest(), rows
