"""Batch planning: many single-target tours from a file, in chunks, in parallel, resumable.

``dubtour batch INPUT --out OUTPUT`` (and :func:`run`) reads one touring problem a row from CSV,
JSON Lines or Parquet, checks every row, solves the valid rows with :func:`dubtour.solve_tours`
one call per chunk, and writes every input row back with its answer or its error. This module
knows files, columns, units of the columns, threads and clusters; it knows no geometry.

Columns
    ``start_x, start_y, start_heading, goal_x, goal_y, goal_heading, target_x, target_y, radius,
    approach, depart`` are required; ``words`` (a family such as ``ccc`` or a list such as
    ``LSL,RSR``) is optional, and an absent column or an empty cell means ``all``. Headings are in
    radians; ``start_heading_deg`` / ``goal_heading_deg`` instead mean degrees (converted here, at
    the edge; giving both spellings of one heading is refused). ``approach`` (la) and ``depart``
    (lb) have no default: a silent 0 would hide a misspelt column. A required column that is absent
    refuses the job (the column named, with a near miss among the input's columns as "did you
    mean"), rather than giving every row the same error. A cell that is empty, not a number, not
    finite, a heading beyond ``rows.MAX_HEADING`` (1e5 rad), a radius <= 0, approach + depart < 0 or
    an unknown word gives that row an ``error`` naming the column and the value; the other rows go
    on. A row where no tour exists with the allowed words gets ``no tour exists with words ...``. A
    radians column holding more than a full turn (|h| > 2 pi) is warned about once: such values are
    most likely degrees, to be named ``*_deg``. A CSV line that cannot be read (the wrong number of
    fields, a broken quote) is that row's error; a quote left open on its line is the error of that
    line alone, not of every line it would swallow.

Output
    Every input column, then ``heading`` (alpha*, radians), ``length``, ``legs_length``,
    ``inbound_word``, ``outbound_word``, ``optimum``, ``infimum_heading``, ``infimum_length``
    and ``error`` ("" where solved; the answer columns are null where not). As in
    :func:`dubtour.solve_tour`, where the optimum is a breakpoint ``heading`` and ``length`` are
    a margin inside it (so that code which wraps angles naively flies the same length) and the
    infimum columns are the exact one-sided limit; at a stationary optimum they are equal.
    Rows come out in input order. The format follows the suffix
    (``.parquet`` or ``.csv``). Parquet input columns are copied with their own types; CSV and JSON
    Lines carry no types, so there the problem columns are written as float64 (null where the cell
    was empty or not a number: the error quotes it) and every other column as text. Two counts
    appear in messages, each named: ``row N`` counts the rows of the output from 1 (the header and
    blank lines are not rows), ``line N`` is a line of the input file as an editor numbers it (the
    header of a CSV file is line 1).

Crash safety and ``--resume``
    While the job runs, results go to a folder beside the output, ``OUTPUT.parts/``::

        OUTPUT.parts/.lock                 held (flock) by the run that owns the folder
        OUTPUT.parts/_manifest.json        the input's size and sha256, grid, output columns,
                                           and a record per part: first row, rows, errors,
                                           bytes, sha256; replaced atomically
        OUTPUT.parts/part-00000000.parquet rows 0 .. k-1, then the next chunk, ... (or .csv,
        OUTPUT.parts/part-00000001.parquet each with its header)

    Each part is written to a dot-file, flushed to disk and renamed, so every ``part-*`` file is
    complete and readable (``pyarrow.dataset.dataset("OUTPUT.parts")`` reads them all, in input
    order); parts are written in input order, each followed by the manifest. When the last part
    is in, the parts are joined into a dot-file in the folder, which is renamed onto OUTPUT,
    and the folder is removed. A run killed at any moment therefore leaves either the complete
    OUTPUT or a folder of complete parts, and nothing else. ``--resume`` reads the manifest,
    removes temporary files and any part past the manifest's count (written just before the
    kill), checks every part's size and sha256 against its record and recomputes the rows of
    any that do not match (truncated, edited, replaced, missing), skips the rows done, and
    carries on with the next part number; so no row is lost and none written twice. It
    refuses if the input's content (its sha256, read once at the start) changed or the grid
    differs. ``--resume`` on an existing OUTPUT reports it complete only if it is this job's:
    its columns are the ones this job writes and its problem columns, row by row, this
    input's; otherwise the job is refused.

    One run at a time: the lock is taken before anything in the folder is touched, so a second
    run on the same output (with or without ``--resume``) is refused while the first holds it.

Exit status and job errors
    A job that does not complete raises :class:`BatchError` with a one-line reason (the CLI:
    exit status 2, no traceback): bad options or an input that cannot be read, an output that
    is the input, an output that exists (without ``--resume``), an output held by another run,
    a scheduler address that is not one or a scheduler that does not answer within
    ``executors.CONNECT_TIMEOUT`` (no folder is made before it answers), and an error of the
    system while the job runs (a full disk, an unwritable folder: the parts done are kept for
    ``--resume``). A folder that the output goes into and that does not exist is made.
    Otherwise the status is 0 when every row is solved and 1 when some rows carry an error
    (the output is complete).

Parallelism
    Chunks are checked in this process and solved in threads of it (``workers``, all cores by
    default): the compiled solver releases the GIL while it solves a chunk, so the threads
    share the cores with no process to start and nothing to copy. Or they are solved on an
    existing Dask cluster with ``scheduler="tcp://host:8786"`` (the workers need dubtour
    installed). At most two chunks per worker are in flight or waiting to be written, so
    memory is bounded by the chunk size, not by the input size.

The package, one module a room
    ``readers`` (CSV, JSON Lines and Parquet in, as tables of raw rows), ``rows`` (which column
    feeds which field; every row checked, per-row errors; answers back into a table),
    ``executors`` (where a chunk is solved), ``parts`` (the parts folder, its lock and
    manifest, the final join), ``progress`` (the bar or plain lines) and ``job`` (:func:`run`:
    options, the output, the chunk loop, the summary). ``columns`` and ``errors`` hold the
    names and the one error they share. Everything documented here is importable from
    ``dubtour.batch``.
"""

from __future__ import annotations

from .columns import HEADING_COLUMNS, PROBLEM_COLUMNS, RESULT_SCHEMA, WORDS_COLUMN
from .errors import BatchError
from .executors import DEFAULT_GRID, default_workers, solve_payload
from .job import DEFAULT_CHUNK_SIZE, BatchSummary, run
from .parts import MANIFEST, OUTPUT_FORMATS
from .readers import INPUT_FORMATS, open_source, suffix_format

__all__ = ["BatchError", "BatchSummary", "DEFAULT_CHUNK_SIZE", "DEFAULT_GRID", "HEADING_COLUMNS",
           "INPUT_FORMATS", "MANIFEST", "OUTPUT_FORMATS", "PROBLEM_COLUMNS", "RESULT_SCHEMA",
           "WORDS_COLUMN", "open_source", "run", "solve_payload",
           "suffix_format", "default_workers"]
