"""dubtour batch, the job (issue 11): a job that cannot complete exits 2 with one line, the parts
are verified before they are trusted, one run at a time holds an output, nothing hidden is left
behind, and --resume trusts only its own work."""

from __future__ import annotations

import errno
import io
import json
import os
import subprocess
import sys
import textwrap
import threading
import time

import pytest

pa = pytest.importorskip("pyarrow")
import pyarrow.parquet as pq  # noqa: E402
from test_batch import cli, one_error_line, problems, read, write_csv, write_parquet  # noqa: E402

from dubtour import batch  # noqa: E402
from dubtour.batch import executors, parts  # noqa: E402


def quiet(**kw):
    return dict(progress=False, stream=open(os.devnull, "w"), **kw)  # noqa: SIM115


def reference(tmp_path, src, suffix, chunk=4):
    ref = tmp_path / f"ref{suffix}"
    batch.run(src, ref, workers=1, chunk_size=chunk, **quiet())
    return ref


def stop_before_the_join(monkeypatch, src, out, chunk=4):
    """Run a job to its last part and stop it before the final join (as a kill would)."""

    def killed(self, *a, **k):
        raise KeyboardInterrupt

    with monkeypatch.context() as m:
        m.setattr(parts.PartStore, "assemble", killed)
        with pytest.raises(KeyboardInterrupt):
            batch.run(src, out, workers=1, chunk_size=chunk, **quiet())
    assert not os.path.exists(out) and os.path.isdir(f"{out}.parts")


def test_an_unwritable_output_folder_exits_2(tmp_path, monkeypatch):
    write_csv(tmp_path / "in.csv", problems(3, seed=20))
    real = os.mkdir

    def refused(path, *a, **k):
        if str(path).startswith(str(tmp_path / "out.csv")):
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))
        return real(path, *a, **k)

    monkeypatch.setattr(os, "mkdir", refused)
    line = one_error_line(cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "-j", 1))
    assert "Permission denied" in line
    assert sorted(os.listdir(tmp_path)) == ["in.csv"]


def test_a_full_disk_exits_2_and_resume_finishes(tmp_path, monkeypatch):
    write_csv(tmp_path / "in.csv", problems(24, seed=21))
    ref = reference(tmp_path, tmp_path / "in.csv", ".csv")
    real, calls = os.fsync, []

    def full(fd):
        calls.append(fd)
        if len(calls) > 4:  # the first parts go in, then the disk is full
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd)

    with monkeypatch.context() as m:
        m.setattr(os, "fsync", full)
        line = one_error_line(cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "-j", 1,
                                  "--chunk-size", 4))
    assert "No space left on device" in line and "--resume" in line
    assert not (tmp_path / "out.csv").exists()
    done = cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "-j", 1, "--chunk-size", 4,
               "--resume")
    assert done.exit_code == 0, done.output
    assert (tmp_path / "out.csv").read_bytes() == ref.read_bytes()


def test_the_manifest_records_each_parts_rows_and_sha256(tmp_path, monkeypatch):
    import hashlib

    write_csv(tmp_path / "in.csv", problems(10, seed=22))
    stop_before_the_join(monkeypatch, tmp_path / "in.csv", tmp_path / "out.csv")
    folder = tmp_path / "out.csv.parts"
    manifest = json.loads((folder / batch.MANIFEST).read_text())
    records = manifest["part_records"]
    assert [(r["first_row"], r["rows"]) for r in records] == [(0, 4), (4, 4), (8, 2)]
    for i, r in enumerate(records):
        data = (folder / f"part-{i:08d}.csv").read_bytes()
        assert r["sha256"] == hashlib.sha256(data).hexdigest() and r["bytes"] == len(data)
    assert (manifest["parts"], manifest["rows"]) == (3, 10)
    assert manifest["input_sha256"] == hashlib.sha256(
        (tmp_path / "in.csv").read_bytes()).hexdigest()


@pytest.mark.parametrize("damage", ["truncated", "lines-removed", "empty-folder",
                                    "parquet-damaged", "parquet-truncated", "missing"])
def test_resume_recomputes_the_parts_that_do_not_match(tmp_path, monkeypatch, damage):
    suffix = ".parquet" if damage.startswith("parquet") else ".csv"
    write_parquet(tmp_path / "in.parquet", problems(20, seed=22, words=["all", "csc"]))
    ref = reference(tmp_path, tmp_path / "in.parquet", suffix)
    out = tmp_path / f"out{suffix}"
    stop_before_the_join(monkeypatch, tmp_path / "in.parquet", out)
    part = tmp_path / f"out{suffix}.parts" / f"part-00000002{suffix}"
    data = part.read_bytes()
    if damage in ("truncated", "parquet-truncated"):
        part.write_bytes(data[: len(data) // 2])
    elif damage == "lines-removed":
        lines = data.splitlines(keepends=True)
        part.write_bytes(b"".join(lines[:2] + lines[4:]))
    elif damage == "empty-folder":
        part.unlink()
        part.mkdir()
    elif damage == "parquet-damaged":
        middle = len(data) // 2
        part.write_bytes(data[:middle] + bytes(64) + data[middle + 64:])
    else:
        part.unlink()
    result = cli(tmp_path / "in.parquet", "--out", out, "-j", 1, "--chunk-size", 4, "--resume")
    assert result.exit_code in (0, 1), result.output
    assert "recomputing" in result.output and "part 2" in result.output
    assert "20 rows" in result.output
    if suffix == ".csv":
        assert out.read_bytes() == ref.read_bytes()
    else:
        assert pq.read_table(out).equals(pq.read_table(ref))
    assert not (tmp_path / f"out{suffix}.parts").exists()


def test_a_second_run_on_the_same_output_is_refused_while_the_first_holds_it(tmp_path,
                                                                              monkeypatch):
    write_csv(tmp_path / "in.csv", problems(12, seed=23))
    ref = reference(tmp_path, tmp_path / "in.csv", ".csv")
    started, release = threading.Event(), threading.Event()
    real = executors.solve_payload

    def held(payload, grid):
        started.set()
        release.wait(20)
        return real(payload, grid)

    monkeypatch.setattr(executors, "solve_payload", held)
    first: dict = {}

    def run_first():
        try:
            first["summary"] = batch.run(tmp_path / "in.csv", tmp_path / "out.csv", workers=1,
                                         chunk_size=4, **quiet())
        except BaseException as exc:  # noqa: BLE001 - reported below
            first["error"] = exc

    thread = threading.Thread(target=run_first)
    thread.start()
    try:
        assert started.wait(60)
        for extra in ([], ["--resume"]):
            line = one_error_line(cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv",
                                      "-j", 1, "--chunk-size", 4, *extra))
            assert "another dubtour batch" in line and ".lock" in line
    finally:
        release.set()
        thread.join(60)
    assert "error" not in first, first
    assert (tmp_path / "out.csv").read_bytes() == ref.read_bytes()
    assert sorted(os.listdir(tmp_path)) == ["in.csv", "out.csv", "ref.csv"]


def test_a_kill_during_the_join_leaves_no_hidden_file(tmp_path):
    write_csv(tmp_path / "in.csv", problems(8, seed=24))
    script = textwrap.dedent("""
        import os, signal, sys
        from dubtour import batch
        real = os.replace
        def replace(src, dst, *a, **k):
            if os.path.abspath(dst) == os.path.abspath(sys.argv[2]):
                os.kill(os.getpid(), signal.SIGKILL)  # the join is written, not yet renamed
            return real(src, dst, *a, **k)
        os.replace = replace
        batch.run(sys.argv[1], sys.argv[2], workers=1, chunk_size=4, progress=False)
    """)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    killed = subprocess.run([sys.executable, "-c", script, str(tmp_path / "in.csv"),
                             str(tmp_path / "out.csv")], env=env, capture_output=True,
                            timeout=300)
    assert killed.returncode == -9, killed.stderr.decode()
    done = cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "-j", 1, "--resume")
    assert done.exit_code == 0, done.output
    assert sorted(os.listdir(tmp_path)) == ["in.csv", "out.csv"]
    assert read(tmp_path / "out.csv").num_rows == 8


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_resume_on_an_output_of_another_job_is_refused(tmp_path, suffix):
    write_csv(tmp_path / "a.csv", problems(5, seed=25))
    write_csv(tmp_path / "b.csv", problems(5, seed=26))
    assert cli(tmp_path / "a.csv", "--out", tmp_path / f"out{suffix}", "-j", 1).exit_code == 0
    before = (tmp_path / f"out{suffix}").read_bytes()
    line = one_error_line(cli(tmp_path / "b.csv", "--out", tmp_path / f"out{suffix}", "-j", 1,
                              "--resume"))
    assert "not the output of this job" in line
    assert (tmp_path / f"out{suffix}").read_bytes() == before
    again = cli(tmp_path / "a.csv", "--out", tmp_path / f"out{suffix}", "-j", 1, "--resume")
    assert again.exit_code == 0 and "already complete" in again.output


def test_resume_on_a_file_that_merely_has_an_error_column_is_refused(tmp_path):
    write_csv(tmp_path / "in.csv", problems(2, seed=27))
    (tmp_path / "out.csv").write_text("id,error\np0,\np1,\n")
    line = one_error_line(cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "-j", 1,
                              "--resume"))
    assert "not the output of this job" in line
    assert (tmp_path / "out.csv").read_text() == "id,error\np0,\np1,\n"


def test_an_input_edited_in_place_with_its_time_restored_is_detected(tmp_path, monkeypatch):
    write_csv(tmp_path / "in.csv", problems(8, seed=28))
    stop_before_the_join(monkeypatch, tmp_path / "in.csv", tmp_path / "out.csv")
    st = os.stat(tmp_path / "in.csv")
    text = (tmp_path / "in.csv").read_text()
    lines = text.splitlines()
    cells = lines[1].split(",")
    cells[1] = cells[1][:-1] + ("1" if cells[1][-1] != "1" else "2")  # same size
    lines[1] = ",".join(cells)
    (tmp_path / "in.csv").write_text("\n".join(lines) + "\n")
    os.utime(tmp_path / "in.csv", ns=(st.st_atime_ns, st.st_mtime_ns))
    assert os.stat(tmp_path / "in.csv").st_size == st.st_size
    line = one_error_line(cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "-j", 1,
                              "--resume"))
    assert "changed since the interrupted run" in line


@pytest.mark.parametrize("resume", [False, True])
def test_an_output_that_is_the_input_is_refused(tmp_path, resume):
    write_csv(tmp_path / "in.csv", problems(2, seed=31))
    before = (tmp_path / "in.csv").read_bytes()
    line = one_error_line(cli(tmp_path / "in.csv", "--out", tmp_path / "in.csv", "-j", 1,
                              *(["--resume"] if resume else [])))
    assert "is the input" in line
    assert (tmp_path / "in.csv").read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["in.csv"]


@pytest.mark.slow
@pytest.mark.parametrize("address", ["not a url", "tcp://127.0.0.1:9", "tcp://host:notaport",
                                     "http://127.0.0.1:8786"])
def test_a_bad_or_unreachable_scheduler_fails_fast_and_leaves_nothing(tmp_path, address):
    pytest.importorskip("distributed")
    write_csv(tmp_path / "in.csv", problems(2, seed=32))
    t0 = time.monotonic()
    line = one_error_line(cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv",
                              "--scheduler", address))
    assert time.monotonic() - t0 < 20
    assert "scheduler" in line and repr(address) in line
    assert sorted(os.listdir(tmp_path)) == ["in.csv"]


def test_an_output_in_a_missing_folder_creates_it(tmp_path):
    write_csv(tmp_path / "in.csv", problems(2, seed=34))
    result = cli(tmp_path / "in.csv", "--out", tmp_path / "new" / "sub" / "out.csv", "-j", 1)
    assert result.exit_code == 0, result.output
    assert read(tmp_path / "new" / "sub" / "out.csv").num_rows == 2


def test_an_output_under_a_file_exits_2(tmp_path):
    write_csv(tmp_path / "in.csv", problems(2, seed=34))
    line = one_error_line(cli(tmp_path / "in.csv", "--out", tmp_path / "in.csv" / "out.csv"))
    assert "in.csv" in line


def test_progress_after_resume_counts_the_errors_of_the_summary(tmp_path, monkeypatch):
    cols = problems(8, seed=38)
    cols["radius"][0] = -1.0
    cols["radius"][6] = -1.0
    write_csv(tmp_path / "in.csv", cols)
    real, calls = parts.PartStore.write_part, []

    def stop(self, *a, **k):
        calls.append(1)
        if len(calls) > 1:
            raise KeyboardInterrupt
        return real(self, *a, **k)

    with monkeypatch.context() as m:
        m.setattr(parts.PartStore, "write_part", stop)
        with pytest.raises(KeyboardInterrupt):
            batch.run(tmp_path / "in.csv", tmp_path / "out.csv", workers=1, chunk_size=4,
                      **quiet())
    stream = io.StringIO()
    summary = batch.run(tmp_path / "in.csv", tmp_path / "out.csv", workers=1, chunk_size=4,
                        resume=True, progress=False, stream=stream)
    assert summary.errors == 2
    assert stream.getvalue().strip().splitlines()[-1].endswith("2 errors")


def test_the_join_written_with_the_parts_is_the_join_of_the_files(tmp_path, monkeypatch):
    # a new run joins its parts as it writes them; a resumed run joins the files at the end:
    # the same rows in the same row groups (whole parts, at least GROUP_ROWS rows a group)
    monkeypatch.setattr(parts, "GROUP_ROWS", 6)
    write_parquet(tmp_path / "in.parquet", problems(22, seed=31, words=["all", "csc"]))
    streamed = reference(tmp_path, tmp_path / "in.parquet", ".parquet")
    out = tmp_path / "out.parquet"
    stop_before_the_join(monkeypatch, tmp_path / "in.parquet", out)
    result = cli(tmp_path / "in.parquet", "--out", out, "-j", 1, "--chunk-size", 4, "--resume")
    assert result.exit_code in (0, 1), result.output

    def groups(path):
        meta = pq.ParquetFile(path).metadata
        return [meta.row_group(i).num_rows for i in range(meta.num_row_groups)]

    assert groups(streamed) == groups(out) == [8, 8, 6]
    assert pq.read_table(streamed).equals(pq.read_table(out))
    assert pq.read_table(streamed).num_rows == 22


def test_the_job_allocates_from_the_system_pool_and_gives_the_pool_back(tmp_path, monkeypatch):
    """pyarrow's buffers come from the C library's allocator while the job runs (the default
    mimalloc pool re-faults huge pages it gave back); the pool before the job is restored,
    also when the job fails, and a pool chosen by ARROW_DEFAULT_MEMORY_POOL is left alone."""
    from dubtour.batch import job

    write_parquet(tmp_path / "in.parquet", problems(6, seed=3))
    seen = []
    real = job.prepare

    def spy(*a, **k):
        seen.append(pa.default_memory_pool().backend_name)
        return real(*a, **k)

    monkeypatch.setattr(job, "prepare", spy)
    monkeypatch.delenv("ARROW_DEFAULT_MEMORY_POOL", raising=False)
    before = pa.default_memory_pool().backend_name
    batch.run(tmp_path / "in.parquet", tmp_path / "out.parquet", workers=1, **quiet())
    assert seen and set(seen) == {"system"}
    assert pa.default_memory_pool().backend_name == before
    with pytest.raises(batch.BatchError):  # the output exists: refused, the pool given back
        batch.run(tmp_path / "in.parquet", tmp_path / "out.parquet", workers=1, **quiet())
    assert pa.default_memory_pool().backend_name == before
    monkeypatch.setenv("ARROW_DEFAULT_MEMORY_POOL", before)
    seen.clear()
    batch.run(tmp_path / "in.parquet", tmp_path / "out2.parquet", workers=1, **quiet())
    assert set(seen) == {before}
