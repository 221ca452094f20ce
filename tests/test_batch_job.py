"""dubtour batch, the job (issue 11): the counts shown after --resume are the summary's, and a
scheduler that is not one or does not answer is refused fast, leaving nothing behind."""

from __future__ import annotations

import io
import os
import time

import pytest

pa = pytest.importorskip("pyarrow")
from test_batch import cli, problems, write_csv  # noqa: E402

from dubtour import batch  # noqa: E402
from dubtour.batch import parts  # noqa: E402


def one_error_line(result) -> str:
    """The job's reason: exit 2, one line starting 'Error', no traceback."""
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    lines = [line for line in result.output.splitlines() if line.startswith("Error")]
    assert len(lines) == 1, result.output
    return lines[0]


def quiet(**kw):
    return dict(progress=False, stream=open(os.devnull, "w"), **kw)  # noqa: SIM115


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
