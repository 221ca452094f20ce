"""The part store: the parts folder beside the output, its manifest, the final join."""

from __future__ import annotations

import json
import os
import shutil

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pcsv
import pyarrow.parquet as pq

from ..atomic import atomic_path
from .errors import BatchError

OUTPUT_FORMATS = {".parquet": "parquet", ".csv": "csv"}
MANIFEST = "_manifest.json"  # "_" and "." files are not data to pyarrow.dataset


def _fsync(path: str) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class PartStore:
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


def count_errors(output: str, kind: str) -> int:
    if kind == "parquet":
        col = pq.read_table(output, columns=["error"]).column("error")
    else:
        opts = pcsv.ConvertOptions(include_columns=["error"],
                                   column_types={"error": pa.string()},
                                   strings_can_be_null=False)
        col = pcsv.read_csv(output, convert_options=opts).column("error")
    return int(pc.sum(pc.not_equal(pc.fill_null(col, ""), "")).as_py() or 0)

