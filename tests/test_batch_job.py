"""dubtour batch, the job (issue 11): the counts shown after --resume are the summary's."""

from __future__ import annotations

import io
import os

import pytest

pa = pytest.importorskip("pyarrow")
from test_batch import problems, write_csv  # noqa: E402

from dubtour import batch  # noqa: E402
from dubtour.batch import parts  # noqa: E402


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
