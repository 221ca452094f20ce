"""Fuzzing the command line and the mission reader with hypothesis.

``dubtour path``, ``tour`` and ``plan`` get random arguments (good values, nasty numbers,
control characters, out-of-bound headings, output names that are folders, missing or the
input) and random mission files (a good one mutated: keys dropped, values replaced by any TOML
value, bytes spliced in), each run in a fresh temporary folder. Whatever happens:

- no traceback: the command ends by exit status 0 or 2 (the documented set for these
  subcommands; 1 is for batch rows);
- no file appears outside what was asked for (the named outputs);
- a failed run (exit 2) leaves the folder exactly as it was: no partial output;
- the mission reader either reads the file or raises MissionFileError.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from dubtour.cli import main
from dubtour.errors import MissionFileError
from dubtour.mission_file import OUTPUT_SUFFIXES, load_mission

pytestmark = pytest.mark.slow  # hypothesis drives the CLI

# A fast, repeatable default (about 10 s); DUBTOUR_FUZZ=N runs N examples a test, at random.
DEEP = int(os.environ.get("DUBTOUR_FUZZ", "0"))
FUZZ = settings(max_examples=DEEP or 60, deadline=None, derandomize=not DEEP,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

NASTY = ["nan", "inf", "-inf", "1e400", "", " ", "1e15", "-1e10", "1e-320", "0x10", "1_0",
         "٣", "\x00", "\x1b[2J", "é", "1,2", "--", "-0", "5729578", "1e5rad", "90°", "90 deg",
         "rad", "°"]
GOOD = st.one_of(st.integers(-10, 10).map(str), st.floats(-50, 50).map(lambda v: f"{v:.3f}"))
BAD = st.one_of(st.sampled_from(NASTY), st.floats(allow_nan=True, allow_infinity=True).map(repr))
NUMBER = st.one_of(GOOD, GOOD, GOOD, BAD)  # mostly good: most runs should get far
RADIUS = st.one_of(st.sampled_from(["1", "0.5", "2.5"]), st.just("1"), BAD)


def triple(n=3):
    good = st.lists(GOOD, min_size=n, max_size=n)
    return st.one_of(good, good, st.lists(NUMBER, min_size=n - 1, max_size=n + 1)
                     ).map(",".join)


PICTURE = st.sampled_from([None, None, None, "p.png", "p.gif", "missing/p.png", "d.png",
                           "m.toml", "p\x1b.svg"])


def snapshot(folder: Path) -> dict[str, bytes | None]:
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
            for p in folder.rglob("*")}


def run(args: list[str], folder: Path):
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        result = CliRunner().invoke(main, args)
    finally:
        os.chdir(cwd)
    assert result.exception is None or isinstance(result.exception, SystemExit), \
        (args, repr(result.exception))
    assert "Traceback" not in result.output, (args, result.output)
    assert result.exit_code in (0, 2), (args, result.exit_code, result.output)
    event(f"exit {result.exit_code}")
    return result


def check_files(folder: Path, before: dict, result, allowed: set[str]) -> None:
    after = snapshot(folder)
    if result.exit_code != 0:
        assert after == before, (result.output, set(after) ^ set(before))
        return
    new = {k for k in after if k not in before or after[k] != before[k]}
    folders = {k for k in new if after[k] is None}
    files = new - folders
    assert files <= allowed, (files - allowed, result.output)
    for k in folders:  # only folders holding an output
        assert any(f.startswith(k + os.sep) for f in files), (k, result.output)


def setup(folder: Path) -> None:
    (folder / "d.png").mkdir()  # an output name that is a folder
    (folder / "m.toml").write_text(MISSION, encoding="utf-8")


@FUZZ
@given(start=triple(), goal=triple(), radius=RADIUS, words=st.sampled_from(
    ["all", "all", "all", "ccc", "csc", "LSL", "xyz", "", "LSL,RLR"]), as_json=st.booleans(),
       plot=PICTURE)
def test_path(start, goal, radius, words, as_json, plot):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        setup(folder)
        args = ["path", "--start", start, "--goal", goal, "--radius", radius, "--words", words]
        args += ["--json"] * as_json + (["--plot", plot] if plot else [])
        before = snapshot(folder)
        result = run(args, folder)
        check_files(folder, before, result, {plot} if plot else set())


@FUZZ
@given(start=triple(), goal=triple(), target=triple(2), radius=RADIUS,
       approach=st.one_of(st.just("0"), st.just("0.5"), NUMBER),
       depart=st.one_of(st.just("0"), st.just("0.5"), NUMBER),
       method=st.sampled_from(["exact", "exact", "exact", "paper", "grid", "fast"]),
       plot=PICTURE, plot_cost=st.sampled_from([None, None, None, None, "c.png", "p.png"]))
def test_tour(start, goal, target, radius, approach, depart, method, plot, plot_cost):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        setup(folder)
        args = ["tour", "-s", start, "-g", goal, "-t", target, "-r", radius, "--approach",
                approach, "--depart", depart, "--method", method]
        args += (["--plot", plot] if plot else []) + (["--plot-cost", plot_cost]
                                                        if plot_cost else [])
        before = snapshot(folder)
        result = run(args, folder)
        check_files(folder, before, result, {p for p in (plot, plot_cost) if p})


# ------------------------------------------------------------------------ mission files

MISSION = """\
[vehicle]
radius = "60 m"
speed = "20 m/s"
altitude = "100 m"

[origin]
lat = 47.0
lon = 8.0

[start]
x = "0 m"
y = "0 m"
heading = "90 deg"

[goal]
x = "0 m"
y = "-150 m"
course = "180 deg"

[[targets]]
name = "T"
x = "300 m"
y = "200 m"
approach = "40 m"
depart = "10 m"
window = ["10 deg", "200 deg"]

[planner]
samples = 12
"""
LINES = MISSION.splitlines()

TOML_VALUE = st.one_of(
    st.sampled_from(['"1e200 m"', '"1e-300 deg"', '"1e9 m"', '"15000 km"', '"-5 m"',
                     '"0 m"', '"nan m"', '"1e15 deg"', '"90°"', '"12 deg/s"', '"T\\u0001"',
                     '"\\u001b[31m"', '""', '"x"', "9223372036854775807", "-1", "0", "3",
                     "2049", "true", "[]", '["0 deg", "0 deg"]', '["0 deg", "360 deg"]',
                     "1979-05-27", "{ a = 1 }", "inf", "nan", "1e308", "-91.0", "181.0",
                     "8.0", "47.0", '"all"', '"ccc"', '"LSX"']),
    st.integers().map(str),
    st.floats().map(lambda v: "nan" if v != v else ("inf" if v == float("inf") else
                                                    ("-inf" if v == -float("inf") else repr(v)))),
    st.text(max_size=8).map(lambda s: '"' + s.replace("\\", "\\\\").replace('"', '\\"')
                            .replace("\n", "\\n") + '"'),
)


@st.composite
def mission_text(draw) -> bytes:
    lines = list(LINES)
    for _ in range(draw(st.sampled_from([0, 0, 0, 1, 1, 2, 4]))):
        i = draw(st.integers(0, len(lines) - 1))
        kind = draw(st.sampled_from(["replace", "replace", "drop", "dup", "key"]))
        if kind == "drop":
            del lines[i]
        elif kind == "dup":
            lines.insert(i, lines[i])
        elif kind == "key" or "=" not in lines[i]:
            key = draw(st.sampled_from(["radius", "bank_angle", "turn_rate", "lat", "lon",
                                        "heading", "course", "samples", "name", "window",
                                        "course_window", "words", "refine", "aproach"]))
            lines.insert(i + 1, f"{key} = {draw(TOML_VALUE)}")
        else:
            key = lines[i].split("=")[0].strip()
            lines[i] = f"{key} = {draw(TOML_VALUE)}"
    data = ("\n".join(lines) + "\n").encode("utf-8", "surrogatepass")
    prefix = draw(st.sampled_from([b"", b"", b"", b"\xef\xbb\xbf", b"\xff", b"\x00"]))
    return prefix + data


@settings(max_examples=DEEP or 200, deadline=None, derandomize=not DEEP,
          suppress_health_check=[HealthCheck.too_slow])
@given(data=mission_text())
def test_mission_reader(data):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "m.toml"
        path.write_bytes(data)
        try:
            spec = load_mission(path)
        except MissionFileError:
            return
        assert spec.targets and spec.vehicle.radius > 0


@FUZZ
@given(data=mission_text(),
       out=st.sampled_from([".", "out", "out", "out/deeper", "m.toml", "d.png", "/proc", "",
                            "o\x1bx"]),
       formats=st.one_of(st.none(), st.none(), st.lists(st.sampled_from(
           ["plan", "wpl", "kml", "geojson", "csv", "json", "gpx"]), max_size=3).map(
           ",".join)),
       spacing=st.sampled_from(["25 m"] * 6 + ["5 m", "1 km", "0 m", "-3 m", "1e-9 m",
                                             "abc", "10", "1e400 m", "nan m", "2 ft"]),
       plot=st.sampled_from([None] * 8 + ["m.png", "out/p.svg", "d.png", "p.gif"]),
       as_json=st.booleans(),
       name=st.sampled_from(["m.toml", "m.toml", "m.json", "m\udcff.toml"]))
def test_plan(data, out, formats, spacing, plot, as_json, name):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        setup(folder)
        (folder / "m.toml").unlink()
        (folder / name).write_bytes(data)
        args = ["plan", name, "--out", out, "--spacing", spacing]
        args += (["--format", formats] if formats is not None else [])
        args += (["--plot", plot] if plot else []) + ["--json"] * as_json
        before = snapshot(folder)
        result = run(args, folder)
        stem = name.rsplit(".", 1)[0]
        allowed = {os.path.normpath(os.path.join(out, stem + s))
                   for s in OUTPUT_SUFFIXES.values()}
        allowed |= {os.path.normpath(plot)} if plot else set()
        check_files(folder, before, result, allowed)
        if result.exit_code == 0:
            assert (folder / name).read_bytes() == data  # the input is never written
