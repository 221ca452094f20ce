"""dubtour batch, reading and checking rows (issue 11): a broken CSV quote costs its own line,
a missing or misspelt column stops the job up front, and headings that cannot be right are
refused by row or warned about."""

from __future__ import annotations

import os

import pytest

pa = pytest.importorskip("pyarrow")
from test_batch import cli, one_error_line, problems, read, write_csv  # noqa: E402


def test_an_unterminated_quote_is_its_rows_error_and_the_rest_go_on(tmp_path):
    cols = problems(5, seed=29)
    write_csv(tmp_path / "in.csv", cols)
    lines = (tmp_path / "in.csv").read_text().splitlines()
    lines[2] = lines[2].replace(",", ',"', 1)  # row 2: a quote that never closes
    (tmp_path / "in.csv").write_text("\n".join(lines) + "\n")
    result = cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "-j", 1)
    assert result.exit_code == 1, result.output
    assert "5 rows, 1 with an error" in result.output
    out = read(tmp_path / "out.csv").to_pylist()
    assert out[1]["error"].startswith("line 3: not valid CSV")
    assert "quote" in out[1]["error"]
    for i in (0, 2, 3, 4):
        assert out[i]["error"] == "" and out[i]["id"] == cols["id"][i]


def test_a_quoted_line_break_is_still_one_field(tmp_path):
    cols = problems(3, seed=30)
    cols["id"][1] = "two\nlines"
    names = list(cols)
    with open(tmp_path / "in.csv", "w", encoding="utf-8") as f:
        f.write(",".join(names) + "\n")
        for row in zip(*cols.values(), strict=True):
            f.write(",".join(f'"{v}"' if isinstance(v, str) else repr(v) for v in row) + "\n")
    result = cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "-j", 1)
    assert result.exit_code == 0, result.output
    assert read(tmp_path / "out.csv").column("id").to_pylist() == cols["id"]


@pytest.mark.parametrize("case", ["missing", "misspelt", "misspelt-heading"])
def test_a_missing_or_misspelt_column_is_a_job_error(tmp_path, case):
    cols = problems(3, seed=33)
    if case == "missing":
        del cols["depart"]
    elif case == "misspelt":
        cols["dpart"] = cols.pop("depart")
    else:
        cols["goal_headng"] = cols.pop("goal_heading")
    write_csv(tmp_path / "in.csv", cols)
    line = one_error_line(cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "-j", 1))
    if case == "missing":
        assert "'depart'" in line and "did you mean" not in line
    elif case == "misspelt":
        assert "'depart'" in line and "did you mean 'dpart'" in line
    else:
        assert "'goal_heading'" in line and "did you mean 'goal_headng'" in line
    assert sorted(os.listdir(tmp_path)) == ["in.csv"]


def test_a_radians_column_that_looks_like_degrees_is_warned_about_once(tmp_path):
    cols = problems(6, seed=35)
    cols["goal_heading"] = [0.0, 90.0, 180.0, 270.0, 45.0, 1.0]
    write_csv(tmp_path / "in.csv", cols)
    result = cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "-j", 1, "--chunk-size", 2)
    assert result.exit_code in (0, 1), result.output
    warnings = [line for line in result.output.splitlines() if "goal_heading_deg" in line]
    assert len(warnings) == 1, result.output
    assert "radians" in warnings[0] and "holds 90 " in warnings[0]  # the first seen
    assert "start_heading_deg" not in result.output


def test_degrees_in_a_deg_column_and_small_radians_are_not_warned_about(tmp_path):
    write_csv(tmp_path / "in.csv", problems(6, seed=36, degrees=True))
    result = cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "-j", 1)
    assert result.exit_code in (0, 1) and "name the column" not in result.output


def test_a_heading_beyond_the_bound_is_its_rows_error(tmp_path):
    cols = problems(4, seed=37, degrees=True)
    cols["goal_heading"][1] = 1e10
    cols["goal_heading"][2] = -2e5
    cols["start_heading_deg"][3] = 1e9
    write_csv(tmp_path / "in.csv", cols)
    result = cli(tmp_path / "in.csv", "--out", tmp_path / "out.csv", "-j", 1)
    assert result.exit_code == 1, result.output
    errors = read(tmp_path / "out.csv").column("error").to_pylist()
    assert errors[0] == ""
    assert errors[1].startswith("goal_heading: |heading| must be at most 100000 rad")
    assert errors[2].startswith("goal_heading: |heading| must be at most 100000 rad")
    assert errors[3].startswith("start_heading_deg: |heading| must be at most")
    assert "deg" in errors[3]
