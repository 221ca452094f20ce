"""dubtour batch: one-by-one answers, input formats, bad rows, exit statuses, kill -9 and
--resume, and the Dask path on a real local cluster."""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pa = pytest.importorskip("pyarrow")
import pyarrow.csv as pcsv  # noqa: E402
import pyarrow.dataset as pds  # noqa: E402
import pyarrow.parquet as pq  # noqa: E402
from click.testing import CliRunner  # noqa: E402

from dubtour import batch, solve_tour  # noqa: E402
from dubtour.cli import main  # noqa: E402
from dubtour.errors import DubtourError  # noqa: E402

RESULTS = ["heading", "length", "legs_length", "inbound_word", "outbound_word", "optimum",
           "error"]


def one_error_line(result) -> str:
    """The job's reason: exit 2, one line starting 'Error', no traceback."""
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    lines = [line for line in result.output.splitlines() if line.startswith("Error")]
    assert len(lines) == 1, result.output
    return lines[0]


def problems(n: int, seed: int = 0, words=None, degrees: bool = False) -> dict[str, list]:
    """Random problems: positions in a box of +-3 radii, la in [0, 1], lb in [-0.3, 1]."""
    rng = np.random.default_rng(seed)
    la = rng.uniform(0, 1, n)
    lb = np.maximum(rng.uniform(-0.3, 1, n), -la)
    cols = {
        "id": [f"p{i}" for i in range(n)],
        "start_x": rng.uniform(-3, 3, n), "start_y": rng.uniform(-3, 3, n),
        "start_heading": rng.uniform(0, 2 * np.pi, n),
        "goal_x": rng.uniform(-3, 3, n), "goal_y": rng.uniform(-3, 3, n),
        "goal_heading": rng.uniform(0, 2 * np.pi, n),
        "target_x": rng.uniform(-3, 3, n), "target_y": rng.uniform(-3, 3, n),
        "radius": rng.choice([0.5, 1.0, 2.0], n), "approach": la, "depart": lb,
    }
    if degrees:
        cols["start_heading_deg"] = np.degrees(cols.pop("start_heading"))
    if words is not None:
        cols["words"] = [words[i % len(words)] for i in range(n)]
    return {k: (v.tolist() if isinstance(v, np.ndarray) else list(v)) for k, v in cols.items()}


def write_csv(path, cols: dict[str, list]) -> None:
    names = list(cols)
    with open(path, "w", encoding="utf-8") as f:
        f.write(",".join(names) + "\n")
        for row in zip(*cols.values(), strict=True):
            f.write(",".join(repr(v) if isinstance(v, float) else str(v) for v in row) + "\n")


def write_jsonl(path, cols: dict[str, list]) -> None:
    with open(path, "w", encoding="utf-8") as f:
        for row in zip(*cols.values(), strict=True):
            f.write(json.dumps(dict(zip(cols, row, strict=True))) + "\n")


def write_parquet(path, cols: dict[str, list]) -> None:
    pq.write_table(pa.table(cols), path)


def read(path) -> pa.Table:
    if str(path).endswith(".parquet"):
        return pq.read_table(path)
    types = {n: pa.string() for n in ("id", "words", "inbound_word", "outbound_word",
                                      "optimum", "error")}
    return pcsv.read_csv(path, convert_options=pcsv.ConvertOptions(
        column_types=types, strings_can_be_null=False, quoted_strings_can_be_null=False))


def cli(*args):
    return CliRunner().invoke(main, ["batch", *map(str, args)])


def test_batch_equals_one_by_one(tmp_path):
    cols = problems(50, seed=1, words=["all", "ccc", "csc", "LSL,RSR"], degrees=True)
    write_parquet(tmp_path / "in.parquet", cols)
    summary = batch.run(tmp_path / "in.parquet", tmp_path / "out.parquet", workers=1,
                        chunk_size=16)
    out = pq.read_table(tmp_path / "out.parquet").to_pylist()
    assert [r["id"] for r in out] == cols["id"]
    no_tour = moved = 0
    for i, row in enumerate(out):
        start = (cols["start_x"][i], cols["start_y"][i], math.radians(cols["start_heading_deg"][i]))
        goal = (cols["goal_x"][i], cols["goal_y"][i], cols["goal_heading"][i])
        target = (cols["target_x"][i], cols["target_y"][i])
        try:
            ref = solve_tour(start, goal, target, cols["radius"][i], approach=cols["approach"][i],
                             depart=cols["depart"][i], words=cols["words"][i])
        except DubtourError as exc:
            assert "no tour exists" in str(exc)
            assert row["error"].startswith(f"no tour exists with words {cols['words'][i]}")
            assert row["length"] is None and row["heading"] is None
            no_tour += 1
            continue
        assert row["error"] == ""
        assert row["length"] == pytest.approx(ref.length, rel=1e-12)
        assert row["legs_length"] == pytest.approx(ref.legs_length, rel=1e-12)
        assert math.cos(row["heading"]) == pytest.approx(math.cos(ref.heading), abs=1e-9)
        assert math.sin(row["heading"]) == pytest.approx(math.sin(ref.heading), abs=1e-9)
        assert (row["inbound_word"], row["outbound_word"]) == (ref.inbound.word,
                                                               ref.outbound.word)
        assert row["optimum"] == ref.optimum
        # a breakpoint optimum: the robust heading as in solve_tour, and the infimum beside it
        assert row["infimum_length"] == pytest.approx(ref.infimum_length, rel=1e-12)
        assert math.cos(row["infimum_heading"]) == pytest.approx(math.cos(ref.infimum_heading),
                                                                 abs=1e-9)
        assert row["infimum_length"] <= row["length"]
        moved += row["heading"] != row["infimum_heading"]
    assert summary.rows == 50 and summary.errors == no_tour < 50
    assert moved >= 5  # rows whose optimum is a breakpoint


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """Twenty problems (start heading in degrees), solved once from Parquet as the reference."""
    folder = tmp_path_factory.mktemp("small")
    cols = problems(20, seed=2, words=["all", "", "csc"], degrees=True)
    write_parquet(folder / "in.parquet", cols)
    batch.run(folder / "in.parquet", folder / "ref.parquet", workers=1, chunk_size=8)
    return folder, cols, pq.read_table(folder / "ref.parquet")


@pytest.mark.parametrize("fmt", ["csv", "jsonl", "parquet", "csv.gz"])
@pytest.mark.parametrize("out", ["csv", "parquet"])
def test_every_input_format_gives_the_same_answers(small, tmp_path, fmt, out):
    folder, cols, ref = small
    src = tmp_path / f"in.{fmt}"
    if fmt == "csv.gz":
        import gzip

        write_csv(tmp_path / "plain.csv", cols)
        with open(tmp_path / "plain.csv", "rb") as f, gzip.open(src, "wb") as g:
            g.write(f.read())
    else:
        {"csv": write_csv, "jsonl": write_jsonl, "parquet": write_parquet}[fmt](src, cols)
    result = cli(src, "--out", tmp_path / f"out.{out}", "--workers", 1, "--chunk-size", 8)
    assert result.exit_code == 0, result.output
    got = read(tmp_path / f"out.{out}")
    assert got.column_names == ref.column_names
    assert got.column("id").to_pylist() == cols["id"]
    for name in RESULTS:
        assert got.column(name).to_pylist() == ref.column(name).to_pylist(), name
    # The problem columns come back as the numbers that were read.
    assert got.column("start_heading_deg").to_pylist() == cols["start_heading_deg"]


def test_bad_rows_are_reported_and_counted_and_the_rest_solved(tmp_path):
    cols = problems(6, seed=3)
    header = list(cols)
    rows = [list(r) for r in zip(*cols.values(), strict=True)]
    rows[1][header.index("start_x")] = "nan"
    rows[2][header.index("radius")] = -1.0
    rows[3][header.index("depart")] = -(rows[3][header.index("approach")] + 0.25)
    rows[4][header.index("goal_y")] = ""
    rows[5][header.index("target_x")] = "abc"
    with open(tmp_path / "in.csv", "w") as f:
        f.write(",".join(header + ["words"]) + "\n")
        for i, r in enumerate(rows):
            w = "bogus" if i == 2 else "all"
            f.write(",".join(repr(v) if isinstance(v, float) else str(v) for v in r)
                    + f",{w}\n")
    result = cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "--workers", 1)
    assert result.exit_code == 1, result.output
    assert "6 rows, 5 with an error" in result.output
    out = read(tmp_path / "out.csv").to_pylist()
    assert [r["id"] for r in out] == cols["id"]
    assert out[0]["error"] == "" and out[0]["length"] > 0 and out[0]["optimum"]
    assert out[1]["error"] == "start_x: not finite: nan"
    assert "radius: must be positive, got -1.0" in out[2]["error"]
    assert "words: unknown word or family 'bogus'" in out[2]["error"]
    assert out[3]["error"].startswith("approach + depart: the constraint segment length must "
                                      "be >= 0")
    assert out[4]["error"] == "goal_y: missing value"
    assert out[5]["error"] == "target_x: not a number: 'abc'"
    for r in out[1:]:
        assert r["length"] is None and r["heading"] is None


def test_csv_lines_with_the_wrong_field_count_are_rows_with_an_error(tmp_path):
    """A short line, a long line and a broken quote each become that row's error, in place;
    blank lines are skipped; the rows around them are solved."""
    cols = problems(3, seed=8)
    write_csv(tmp_path / "in.csv", cols)
    lines = (tmp_path / "in.csv").read_text().splitlines()
    width = len(lines[0].split(","))
    lines.insert(2, "1,2,3")
    lines.insert(3, "")
    lines.insert(4, lines[1] + ",7")
    lines.append('"' + lines[1])
    (tmp_path / "in.csv").write_text("\n".join(lines) + "\n")
    result = cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "--workers", 1)
    assert result.exit_code == 1, result.output
    assert "6 rows, 3 with an error" in result.output
    errors = read(tmp_path / "out.csv").column("error").to_pylist()
    assert errors[0] == errors[3] == errors[4] == ""
    assert errors[1] == f"line 3: 3 fields, the header has {width}"
    assert errors[2] == f"line 5: {width + 1} fields, the header has {width}"
    assert errors[5].startswith("line 8: not valid CSV")
    out = read(tmp_path / "out.csv").to_pylist()
    assert [out[i]["id"] for i in (0, 3, 4)] == cols["id"]


def test_a_row_too_far_in_radii_is_that_rows_error(tmp_path):
    cols = problems(3, seed=9)
    cols["start_x"][1] = 1e300
    cols["radius"][2] = 1e-300
    write_csv(tmp_path / "in.csv", cols)
    result = cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "--workers", 1)
    assert result.exit_code == 1, result.output
    errors = read(tmp_path / "out.csv").column("error").to_pylist()
    assert errors[0] == ""
    assert errors[1].startswith("positions up to 1e+300 from the origin (1e+300 radii) are too")
    assert "radii) are too far for double precision" in errors[2]


def test_jsonl_row_without_a_key_and_a_broken_line(tmp_path):
    cols = problems(3, seed=5)
    write_jsonl(tmp_path / "in.jsonl", cols)
    lines = (tmp_path / "in.jsonl").read_text().splitlines()
    obj = json.loads(lines[1])
    del obj["goal_heading"]
    lines[1] = json.dumps(obj)
    lines.insert(2, "{not json")
    (tmp_path / "in.jsonl").write_text("\n".join(lines) + "\n\n")
    result = cli(tmp_path / "in.jsonl", "--out", tmp_path / "out.csv", "--workers", 1)
    assert result.exit_code == 1
    errors = read(tmp_path / "out.csv").column("error").to_pylist()
    assert errors[0] == "" and errors[3] == ""
    assert errors[1] == "goal_heading: missing value"
    assert errors[2].startswith("line 3: not valid JSON")


@pytest.mark.parametrize("case", ["no-input", "input-suffix", "output-suffix", "output-exists",
                                  "both-headings", "workers", "workers-and-scheduler",
                                  "garbage", "no-scheduler"])
def test_job_errors_exit_2_without_traceback(tmp_path, case):
    cols = problems(2, seed=6)
    write_csv(tmp_path / "in.csv", cols)
    args = [tmp_path / "in.csv", "--out", tmp_path / "out.csv"]
    if case == "no-input":
        args[0] = tmp_path / "absent.csv"
    elif case == "input-suffix":
        (tmp_path / "in.txt").write_text("x")
        args[0] = tmp_path / "in.txt"
    elif case == "output-suffix":
        args[2] = tmp_path / "out.xlsx"
    elif case == "output-exists":
        (tmp_path / "out.csv").write_text("precious")
    elif case == "both-headings":
        cols["start_heading_deg"] = [0.0, 1.0]
        write_csv(tmp_path / "in.csv", cols)
    elif case == "workers":
        args += ["--workers", 0]
    elif case == "workers-and-scheduler":
        args += ["--workers", 2, "--scheduler", "tcp://127.0.0.1:1"]
    elif case == "garbage":
        (tmp_path / "in.parquet").write_bytes(b"not a parquet file")
        args[0] = tmp_path / "in.parquet"
    elif case == "no-scheduler":
        dask = pytest.importorskip("dask")
        pytest.importorskip("distributed")
        args += ["--scheduler", "tcp://127.0.0.1:9"]
    with contextlib.ExitStack() as stack:
        if case == "no-scheduler":
            stack.enter_context(dask.config.set({"distributed.comm.timeouts.connect": "1s"}))
        result = cli(*args)
    assert result.exit_code == 2, result.output
    assert "Error" in result.output and "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    if case == "output-exists":
        assert (tmp_path / "out.csv").read_text() == "precious"
        assert "--resume" in result.output
    if case != "output-exists":
        assert not (tmp_path / "out.csv").exists()


def test_resume_of_a_finished_job_and_of_a_changed_input(tmp_path):
    cols = problems(4, seed=7)
    write_csv(tmp_path / "in.csv", cols)
    assert cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "-j", 1).exit_code == 0
    again = cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "-j", 1, "--resume")
    assert again.exit_code == 0 and "4 rows, 0 with an error" in again.output
    # An interrupted run whose input then changed is refused.
    os.makedirs(tmp_path / "b.csv.parts")
    manifest = {"format": 1, "input_size": 1, "input_mtime_ns": 1, "output_format": "csv",
                "grid": 128, "parts": 0, "rows": 0, "errors": 0, "examples": [],
                "finished": False}
    (tmp_path / "b.csv.parts" / "_manifest.json").write_text(json.dumps(manifest))
    refused = cli(tmp_path / "in.csv", "--out", tmp_path / "b.csv", "-j", 1)
    assert refused.exit_code == 2 and "--resume" in refused.output
    changed = cli(tmp_path / "in.csv", "--out", tmp_path / "b.csv", "-j", 1, "--resume")
    assert changed.exit_code == 2 and "changed since the interrupted run" in changed.output


def test_progress_bar_on_a_terminal(tmp_path):
    import io

    pytest.importorskip("tqdm")
    write_csv(tmp_path / "in.csv", problems(3, seed=8))
    stream = io.StringIO()
    batch.run(tmp_path / "in.csv", tmp_path / "out.csv", workers=1, progress=True,
              stream=stream)
    assert "3/3" in stream.getvalue() and "rows" in stream.getvalue()


def _command(*args):
    return [sys.executable, "-m", "dubtour.cli", "batch", *map(str, args)]


@pytest.mark.slow
def test_kill_9_then_resume_loses_no_row_and_repeats_none(tmp_path):
    n, chunk = 3000, 25  # ~120 parts: the kill lands mid-run even with a much faster solver
    cols = problems(n, seed=9, words=["all", "csc", "ccc"])
    write_parquet(tmp_path / "in.parquet", cols)
    out = tmp_path / "out.csv"
    parts = tmp_path / "out.csv.parts"
    proc = subprocess.Popen(_command(tmp_path / "in.parquet", "--out", out, "--chunk-size",
                                     chunk, "--workers", 2),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    deadline = time.monotonic() + 60
    manifest = {}
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            manifest = json.loads((parts / "_manifest.json").read_text())
        except (OSError, ValueError):
            manifest = {}
        if manifest.get("parts", 0) >= 2:
            break
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)  # the whole job: the command and its workers
    proc.wait()
    assert manifest.get("parts", 0) >= 2 and not manifest["finished"], "not killed mid-run"
    assert not out.exists()

    # What the kill left is readable: every part file, in input order.
    partial = pds.dataset(parts, format="csv").to_table()
    assert partial.num_rows >= 2 * chunk and partial.num_rows % chunk == 0
    assert partial.column("id").to_pylist() == cols["id"][:partial.num_rows]

    resumed = subprocess.run(_command(tmp_path / "in.parquet", "--out", out, "--chunk-size",
                                      chunk, "--workers", 2, "--resume"),
                             capture_output=True, text=True, timeout=300)
    assert resumed.returncode in (0, 1), resumed.stderr
    assert "rows/s" in resumed.stderr and "ETA" in resumed.stderr  # plain lines: not a TTY
    assert not parts.exists()
    got = read(out)
    assert got.column("id").to_pylist() == cols["id"]  # every row once, in order

    batch.run(tmp_path / "in.parquet", tmp_path / "ref.csv", workers=1, chunk_size=chunk,
              progress=False, stream=open(os.devnull, "w"))  # noqa: SIM115
    assert out.read_bytes() == (tmp_path / "ref.csv").read_bytes()


@pytest.mark.slow
def test_dask_local_cluster_gives_the_local_output(tmp_path):
    distributed = pytest.importorskip("distributed")
    cols = problems(120, seed=10, words=["all", "ccc"])
    write_parquet(tmp_path / "in.parquet", cols)
    local = batch.run(tmp_path / "in.parquet", tmp_path / "local.parquet", workers=1,
                      chunk_size=20)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        remote = batch.run(tmp_path / "in.parquet", tmp_path / "dask.parquet", chunk_size=20,
                           scheduler=cluster.scheduler_address)
    assert (remote.rows, remote.errors) == (local.rows, local.errors)
    assert pq.read_table(tmp_path / "dask.parquet").equals(
        pq.read_table(tmp_path / "local.parquet"))


def test_the_default_worker_count_is_every_core(monkeypatch):
    # threads cost nothing to start: every core, whatever the size of the job
    monkeypatch.setattr(batch.executors.os, "sched_getaffinity", lambda pid: {0, 1, 2, 3})
    assert batch.default_workers() == 4


def test_workers_are_threads_of_this_process(tmp_path, monkeypatch):
    """The chunks are solved in threads of the calling process, and the
    output is the one-thread output."""
    import threading

    from dubtour.batch import executors

    seen = set()
    real = executors.solve_payload

    def spy(payload, grid):
        seen.add((os.getpid(), threading.current_thread().name))
        return real(payload, grid)

    monkeypatch.setattr(executors, "solve_payload", spy)
    write_parquet(tmp_path / "in.parquet", problems(64, seed=11))
    batch.run(tmp_path / "in.parquet", tmp_path / "two.parquet", workers=2, chunk_size=4)
    assert {pid for pid, _ in seen} == {os.getpid()}
    assert all(name.startswith("dubtour-batch") for _, name in seen)
    batch.run(tmp_path / "in.parquet", tmp_path / "one.parquet", workers=1, chunk_size=4)
    assert pq.read_table(tmp_path / "two.parquet").equals(pq.read_table(tmp_path / "one.parquet"))
