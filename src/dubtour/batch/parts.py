"""The part store: the parts folder beside the output, its lock and manifest, the final join.

``OUTPUT.parts/`` holds ``.lock`` (flock-ed by the run that owns the folder), ``_manifest.json``
(what is done: a record per part with its first row, row count, error count, size and sha256)
and the parts. Every file is written to a dot-file, flushed and renamed, so a name is only ever
a complete file; the join of the parts into OUTPUT is written into the folder too, then renamed
onto OUTPUT, so a kill at any moment leaves nothing outside the folder, and the next run on
the folder cleans what is left. A part is trusted only if its size and sha256 are the
manifest's: :meth:`PartStore.verify` drops any other, and the job recomputes its rows.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import shutil

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pcsv
import pyarrow.parquet as pq

from .errors import BatchError

OUTPUT_FORMATS = {".parquet": "parquet", ".csv": "csv"}
MANIFEST = "_manifest.json"  # "_" and "." files are not data to pyarrow.dataset
LOCK = ".lock"
FORMAT = 2
"""The manifest's layout (1: before the part records and the input's digest)."""
EXAMPLES = 5
"""Errors quoted in the summary, the first ones in row order."""
_JOIN = ".join.tmp"
GROUP_ROWS = 65536
"""The joined Parquet output's row groups: whole parts, at least this many rows a group."""


def dictionary_columns(schema: pa.Schema) -> list[str]:
    """The columns Parquet stores by dictionary: the strings (word names, kinds of optimum,
    errors: a few values each). pyarrow's default tries a dictionary for every column and gives
    it up on the doubles only after hashing a page of them; that was most of a part's write.

    >>> dictionary_columns(pa.schema([("length", pa.float64()), ("error", pa.string())]))
    ['error']
    """
    return [f.name for f in schema if pa.types.is_string(f.type)]


def sha256_file(path: str) -> str:
    """The sha256 of a file, read in blocks (never whole)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(1 << 20):
            h.update(block)
    return h.hexdigest()


def _write_synced(path: str, data: bytes) -> None:
    with open(path, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def _fsync(path: str) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class _Join:
    """Parts joined into one Parquet file in input order, whole parts to a row group of at
    least GROUP_ROWS rows. ``next``: the part it takes next."""

    def __init__(self, path: str, schema: pa.Schema):
        self.writer = pq.ParquetWriter(path, schema, use_dictionary=dictionary_columns(schema))
        self.group: list[pa.Table] = []
        self.rows = 0
        self.next = 0

    def add(self, table: pa.Table) -> None:
        self.group.append(table)
        self.rows += table.num_rows
        self.next += 1
        if self.rows >= GROUP_ROWS:
            self._flush()

    def _flush(self) -> None:
        self.writer.write_table(pa.concat_tables(self.group), row_group_size=max(self.rows, 1))
        self.group, self.rows = [], 0

    def close(self) -> None:
        if self.group:
            self._flush()
        self.writer.close()


class PartStore:
    def __init__(self, output: str, kind: str, schema: pa.Schema):
        self.output = output
        self.kind = kind
        self.schema = schema
        self.parts = output + ".parts"
        self.ext = "parquet" if kind == "parquet" else "csv"
        self.manifest: dict = {}
        self.created = False
        """This run made the folder (and may remove it if it wrote nothing into it)."""
        self._lock: int | None = None
        self._join: _Join | None = None
        """A new Parquet run joins its parts as it writes them (the join is then ready when
        the last part is; a resumed run joins them at the end, from the files)."""

    def part(self, index: int) -> str:
        return os.path.join(self.parts, f"part-{index:08d}.{self.ext}")

    # -- the lock: one run at a time on an output ---------------------------------------------

    def lock(self) -> None:
        """Hold ``OUTPUT.parts/.lock`` for this run, or refuse naming the run that holds it."""
        path = os.path.join(self.parts, LOCK)
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        except FileNotFoundError:
            raise BatchError(f"{self.parts!r} was removed while this run started (another "
                             f"dubtour batch on {self.output!r} just finished?); run again"
                             ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise BatchError(f"another dubtour batch is writing {self.output!r} (it holds "
                             f"{path!r}); wait for it to end, or stop it first") from None
        self._lock = fd

    @property
    def locked(self) -> bool:
        return self._lock is not None

    def unlock(self) -> None:
        if self._lock is not None:
            os.close(self._lock)  # closing the file releases the flock
            self._lock = None

    def create(self) -> None:
        """Make the folder for a new run and take its lock."""
        try:
            os.mkdir(self.parts)
        except FileExistsError:  # another run made it since we looked
            raise BatchError(f"another dubtour batch is writing {self.output!r} (it made "
                             f"{self.parts!r} as this run started)") from None
        self.created = True
        self.lock()

    def clear(self) -> None:
        """Empty a folder this run holds (a run killed before its first manifest)."""
        for name in os.listdir(self.parts):
            if name != LOCK:
                self._remove(os.path.join(self.parts, name))

    def discard_if_empty(self) -> None:
        """Remove the folder this run made if no part got into it (a job refused early)."""
        self._drop_join()
        if self.created and not self.manifest.get("part_records"):
            shutil.rmtree(self.parts, ignore_errors=True)
            self.created = False
        self.unlock()

    @staticmethod
    def _remove(path: str) -> None:
        if os.path.isdir(path) and not os.path.islink(path):
            shutil.rmtree(path)
        else:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(path)

    # -- the manifest -------------------------------------------------------------------------

    def new(self, identity: dict, grid: int) -> None:
        self.manifest = {"format": FORMAT, **identity, "output_format": self.kind,
                         "columns": self.schema.names, "grid": grid, "part_records": [],
                         "finished": False}
        self.save()
        if self.kind == "parquet":
            self._join = _Join(os.path.join(self.parts, _JOIN), self.schema)

    def save(self) -> None:
        """Replace the manifest atomically, its totals worked out from the part records."""
        m, records = self.manifest, self.manifest["part_records"]
        done = [r for r in records if r["sha256"] is not None]
        m["parts"] = len(records)
        m["rows"] = sum(r["rows"] for r in done)
        m["errors"] = sum(r["errors"] for r in done)
        m["examples"] = [e for r in done for e in r["examples"]][:EXAMPLES]
        tmp = os.path.join(self.parts, "." + MANIFEST + ".tmp")
        _write_synced(tmp, json.dumps(m, separators=(",", ":")).encode())
        os.replace(tmp, os.path.join(self.parts, MANIFEST))

    def load(self) -> dict | None:
        try:
            with open(os.path.join(self.parts, MANIFEST), encoding="utf-8") as f:
                return json.load(f)
        except FileNotFoundError:
            return None
        except ValueError as exc:  # pragma: no cover - the manifest is replaced atomically
            raise BatchError(f"{self.parts}: unreadable manifest ({exc}); remove the folder "
                             "to start over") from None

    # -- the parts ----------------------------------------------------------------------------

    def verify(self) -> list[int]:
        """Check every recorded part against its size and sha256; remove temporaries, parts
        the manifest does not hold and parts that do not match. Returns the parts to do again
        (their records keep their rows, to be recomputed)."""
        records = self.manifest["part_records"]
        known = {os.path.basename(self.part(i)) for i in range(len(records))}
        for name in os.listdir(self.parts):
            if name == LOCK:
                continue
            if name.startswith(".") or (name.startswith("part-") and name not in known):
                self._remove(os.path.join(self.parts, name))  # temporaries; written past it
        bad = []
        for i, r in enumerate(records):
            path = self.part(i)
            if r["sha256"] is not None and os.path.isfile(path) and \
                    os.path.getsize(path) == r["bytes"] and sha256_file(path) == r["sha256"]:
                continue
            if r["sha256"] is not None:
                bad.append(i)
            self._remove(path)
            r.update(sha256=None, bytes=None, errors=0, examples=[])
        if bad:
            self.manifest["finished"] = False
        self.save()
        return bad

    def todo(self) -> tuple[list[tuple[int, int, int]], int, int]:
        """(part, first row, rows) of the parts to do again; the next part; its first row."""
        records = self.manifest["part_records"]
        again = [(i, r["first_row"], r["rows"]) for i, r in enumerate(records)
                 if r["sha256"] is None]
        end = records[-1]["first_row"] + records[-1]["rows"] if records else 0
        return again, len(records), end

    def write_part(self, index: int, first_row: int, table: pa.Table,
                   bad: list[tuple[int, str]]) -> None:
        """Write part ``index`` (rows ``first_row``..) and record it; ``bad``: its (row, error)."""
        table = table.cast(self.schema)
        sink = pa.BufferOutputStream()
        if self.kind == "parquet":
            # a part is read back only by the join: no statistics (they were half its write)
            pq.write_table(table, sink, use_dictionary=dictionary_columns(self.schema),
                           write_statistics=False)
        else:
            pcsv.write_csv(table, sink)
        data = sink.getvalue().to_pybytes()
        final = self.part(index)
        tmp = os.path.join(self.parts, "." + os.path.basename(final) + ".tmp")
        _write_synced(tmp, data)
        os.replace(tmp, final)
        if self._join is not None:
            if index == self._join.next:
                self._join.add(table)
            else:  # a part again, out of order: join from the files at the end instead
                self._drop_join()
        records = self.manifest["part_records"]
        before = sum(len(r["examples"]) for r in records[:index])
        room = max(EXAMPLES - before, 0)  # the first few errors only: the manifest stays small
        record = {"first_row": first_row, "rows": table.num_rows, "errors": len(bad),
                  "examples": [f"row {r + 1}: {e}" for r, e in bad[:room]],
                  "bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
        if index == len(records):
            records.append(record)
        else:
            records[index] = record
        self.save()

    def _drop_join(self) -> None:
        if self._join is not None:
            self._join.close()
            self._join = None

    def header(self) -> bytes:
        sink = pa.BufferOutputStream()
        pcsv.write_csv(self.schema.empty_table(), sink)
        return sink.getvalue().to_pybytes()

    def assemble(self) -> None:
        """Join the parts into the output (written in the folder, then renamed onto the
        output), then remove the folder."""
        parts = self.manifest["parts"]
        tmp = os.path.join(self.parts, _JOIN)
        if self.kind == "parquet":
            join = self._join
            self._join = None
            if join is None or join.next != parts:
                if join is not None:
                    join.close()
                join = _Join(tmp, self.schema)
                for i in range(parts):
                    join.add(pq.read_table(self.part(i), schema=self.schema))
            join.close()
        else:
            header = self.header()
            with open(tmp, "wb") as out:
                out.write(header)
                for i in range(parts):
                    with open(self.part(i), "rb") as f:
                        data = f.read()
                    if not data.startswith(header):  # pragma: no cover - verified
                        raise BatchError(f"{self.part(i)}: unexpected header")
                    out.write(data[len(header):])
        _fsync(tmp)
        os.replace(tmp, self.output)
        shutil.rmtree(self.parts)
        self.unlock()


def count_errors(output: str, kind: str) -> int:
    if kind == "parquet":
        col = pq.read_table(output, columns=["error"]).column("error")
    else:
        opts = pcsv.ConvertOptions(include_columns=["error"],
                                   column_types={"error": pa.string()},
                                   strings_can_be_null=False)
        col = pcsv.read_csv(output, convert_options=opts).column("error")
    return int(pc.sum(pc.not_equal(pc.fill_null(col, ""), "")).as_py() or 0)
