"""The command line at its edges: all-or-nothing outputs, files that cannot be written, names
with control characters, headings out of bounds, one exit-status scheme.

Every failure is exit status 2 with a one-line reason naming the file or option, never a
traceback, and leaves no file behind (nor a folder the command created).
"""

from __future__ import annotations

import json
import os
import stat
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from click.testing import CliRunner

import dubtour
from dubtour.atomic import atomic_files, atomic_path
from dubtour.cli import main
from dubtour.export import TargetPoint

GEO_MISSION = """\
[vehicle]
radius = "80 m"
speed = "20 m/s"
altitude = "120 m"

[origin]
lat = 47.0
lon = 8.0

[start]
x = "0 m"
y = "0 m"
heading = "90 deg"

[goal]
x = "0 m"
y = "-200 m"
heading = "270 deg"

[[targets]]
name = "{name}"
x = "400 m"
y = "300 m"
approach = "50 m"

[planner]
samples = 16
"""
ALL = ("m.plan", "m.waypoints", "m.kml", "m.geojson", "m.csv", "m.json")
ROOT_USER = hasattr(os, "geteuid") and os.geteuid() == 0


def mission(folder: Path, name: str = "T1", file: str = "m.toml", text: str | None = None,
            ) -> Path:
    path = folder / file
    path.write_text(GEO_MISSION.format(name=name) if text is None else text, encoding="utf-8")
    return path


def cli(*args):
    result = CliRunner().invoke(main, [str(a) for a in args])
    assert result.exception is None or isinstance(result.exception, SystemExit), \
        result.exception
    assert "Traceback" not in result.output
    return result


def listing(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else b"<dir>")
            for p in sorted(folder.rglob("*"))}


# ------------------------------------------------------------------- plan: all or nothing

def test_plan_writes_every_format(tmp_path):
    m = mission(tmp_path)
    res = cli("plan", m, "--out", tmp_path / "out")
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(ALL)


def test_output_name_that_is_a_folder_writes_nothing(tmp_path):
    m = mission(tmp_path)
    out = tmp_path / "out"
    (out / "m.kml").mkdir(parents=True)
    before = listing(tmp_path)
    res = cli("plan", m, "--out", out)
    assert res.exit_code == 2
    assert "m.kml" in res.output and "folder" in res.output
    assert "Usage:" in res.output and "plan" in res.output
    assert listing(tmp_path) == before


@pytest.mark.parametrize("suffix", [".json", ".csv"])
def test_output_that_is_the_input_is_refused(tmp_path, suffix, monkeypatch):
    m = mission(tmp_path, file="m" + suffix)
    before = listing(tmp_path)
    monkeypatch.chdir(tmp_path)
    fmt = suffix[1:]
    res = cli("plan", "m" + suffix, "--format", fmt, "--out", ".")
    assert res.exit_code == 2
    assert "mission file itself" in res.output
    assert listing(tmp_path) == before
    assert m.read_text(encoding="utf-8") == GEO_MISSION.format(name="T1")


def test_output_that_links_to_the_input_is_refused(tmp_path):
    m = mission(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    (out / "m.json").symlink_to(m)
    res = cli("plan", m, "--out", out, "--format", "json")
    assert res.exit_code == 2 and "mission file itself" in res.output
    assert m.read_text(encoding="utf-8") == GEO_MISSION.format(name="T1")


def test_rename_failing_half_way_puts_the_old_files_back(tmp_path, monkeypatch):
    m = mission(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    for name in ALL:
        (out / name).write_text("old " + name)
    before = listing(tmp_path)
    real = os.replace
    calls = []

    def flaky(src, dst):
        calls.append(dst)
        if len(calls) == 4:
            raise OSError(28, "No space left on device")
        return real(src, dst)

    monkeypatch.setattr(os, "replace", flaky)
    res = cli("plan", m, "--out", out)
    assert res.exit_code == 2
    assert "No space left" in res.output
    assert listing(tmp_path) == before  # old files back, no temporary left


def test_failure_removes_the_folders_it_made(tmp_path, monkeypatch):
    m = mission(tmp_path)
    import dubtour.cli

    def broken(names):
        raise dubtour.errors.OutputError("x: cannot write: disk full")

    monkeypatch.setattr(dubtour.cli, "atomic_files", broken)
    res = cli("plan", m, "--out", tmp_path / "new" / "deeper")
    assert res.exit_code == 2 and "disk full" in res.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.toml"]


def test_replacing_an_output_keeps_its_mode(tmp_path):
    m = mission(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    for name, mode in (("m.json", 0o600), ("m.kml", 0o640)):
        (out / name).write_text("old")
        os.chmod(out / name, mode)
    old = os.umask(0o022)
    try:
        res = cli("plan", m, "--out", out, "--plot", out / "m.png")
    finally:
        os.umask(old)
    assert res.exit_code == 0, res.output
    assert stat.S_IMODE((out / "m.json").stat().st_mode) == 0o600
    assert stat.S_IMODE((out / "m.kml").stat().st_mode) == 0o640
    assert stat.S_IMODE((out / "m.csv").stat().st_mode) == 0o644
    assert stat.S_IMODE((out / "m.png").stat().st_mode) == 0o644


def test_atomic_path_keeps_the_mode(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    os.chmod(target, 0o600)
    with atomic_path(target) as tmp:
        Path(tmp).write_text("new")
    assert target.read_text() == "new"
    assert stat.S_IMODE(target.stat().st_mode) == 0o600


def test_atomic_files_refuses_a_folder_before_writing(tmp_path):
    (tmp_path / "b.txt").mkdir()
    with pytest.raises(dubtour.errors.OutputError, match="b.txt: is a folder"):
        with atomic_files([tmp_path / "a.txt", tmp_path / "b.txt"]):
            raise AssertionError("not reached")
    assert [p.name for p in tmp_path.iterdir()] == ["b.txt"]


# ------------------------------------------------------------- outputs that cannot be written

@pytest.mark.parametrize("command", [
    ["path", "-s", "0,0,0", "-g", "4,0,1", "-r", "1"],
    ["tour", "-s", "0,0,0", "-g", "4,0,1", "-t", "2,2", "-r", "1"],
])
@pytest.mark.parametrize("where", ["/proc/dubtour-test.png", "{tmp}/missing/p.png"])
def test_pictures_that_cannot_be_written(tmp_path, command, where):
    picture = where.format(tmp=tmp_path)
    res = cli(*command, "--plot", picture)
    assert res.exit_code == 2
    assert os.path.dirname(picture) in res.output
    assert not os.path.exists(picture)


def test_plan_into_proc(tmp_path):
    res = cli("plan", mission(tmp_path), "--out", "/proc")
    assert res.exit_code == 2
    assert "/proc/m." in res.output and "cannot write" in res.output


@pytest.mark.skipif(ROOT_USER, reason="root writes into read-only folders")
def test_plan_into_a_read_only_folder(tmp_path):
    m = mission(tmp_path)
    out = tmp_path / "ro"
    out.mkdir()
    os.chmod(out, 0o500)
    try:
        res = cli("plan", m, "--out", out)
    finally:
        os.chmod(out, 0o700)
    assert res.exit_code == 2 and str(out) in res.output
    assert list(out.iterdir()) == []


def test_mission_file_with_a_byte_order_mark(tmp_path):
    m = tmp_path / "m.toml"
    m.write_bytes(b"\xef\xbb\xbf" + GEO_MISSION.format(name="T1").encode())
    res = cli("plan", m, "--out", tmp_path / "out", "--format", "json")
    assert res.exit_code == 0, res.output


def test_mission_file_name_not_utf8(tmp_path):
    name = os.fsdecode(b"m\xff\x1b[31m.toml")
    m = tmp_path / name
    m.write_text(GEO_MISSION.format(name="T1"), encoding="utf-8")
    out = tmp_path / "out"
    res = cli("plan", m, "--out", out)
    assert res.exit_code == 0, res.output
    assert "\x1b" not in res.output and "\\x1b" in res.output
    kml = next(p for p in out.iterdir() if p.suffix == ".kml")
    ET.parse(kml)  # the document name (the file's stem) is escaped
    doc = json.loads(next(p for p in out.iterdir() if p.suffix == ".json").read_text())
    assert doc["mission"]["name"] == name.removesuffix(".toml")


def test_mission_file_that_is_not_utf8(tmp_path):
    m = tmp_path / "m.toml"
    m.write_bytes(GEO_MISSION.format(name="T\xe9").encode("latin-1"))
    res = cli("plan", m, "--out", tmp_path)
    assert res.exit_code == 2 and "not UTF-8" in res.output


# ------------------------------------------------------------------ control characters

@pytest.mark.parametrize("name", ["T\\u0001", "T\\u0000x", "\\u001b[31mred\\u001b[0m",
                                  "T\\u007f", "a\\u009bb"])
def test_names_with_control_characters_are_refused(tmp_path, name):
    m = mission(tmp_path, name=name)
    res = cli("plan", m, "--out", tmp_path / "out")
    assert res.exit_code == 2
    assert "targets[0].name" in res.output and "control character" in res.output
    assert not any(0 <= ord(c) < 32 and c not in "\n\t" or 0x7f <= ord(c) <= 0x9f
                   for c in res.output)
    assert not (tmp_path / "out").exists()


def test_printable_names_still_parse_in_kml(tmp_path):
    m = mission(tmp_path, name="<a & b> \\\"q\\\" é")
    res = cli("plan", m, "--out", tmp_path / "out", "--format", "kml")
    assert res.exit_code == 0, res.output
    root = ET.parse(tmp_path / "out" / "m.kml").getroot()
    names = [e.text for e in root.iter("{http://www.opengis.net/kml/2.2}name")]
    assert '<a & b> "q" é' in names


@pytest.mark.parametrize("name", ["a\x00", "b\x1b[2J", "c\ud800", "d\uffff", 5])
def test_export_refuses_unprintable_names(name):
    with pytest.raises(dubtour.InvalidParameterError, match="target name"):
        TargetPoint(name, 0.0, 0.0)


# ---------------------------------------------------------------------------- headings

@pytest.mark.parametrize("heading", ["1e15", "-1e10rad", "6e6deg", "1e300"])
def test_cli_refuses_huge_headings(heading):
    res = cli("path", "-s", f"0,0,{heading}", "-g", "4,0,0", "-r", "1")
    assert res.exit_code == 2
    assert "--start" in res.output and heading in res.output


@pytest.mark.parametrize("heading, radians", [("5729577", 99999.99), ("90°", 1.5707963268),
                                              ("-90 °", -1.5707963268), ("1e5rad", 1e5)])
def test_cli_headings_within_the_bound(heading, radians):
    res = cli("path", "-s", f"0,0,{heading}", "-g", "4,0,0", "-r", "1", "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert doc["understood"]["start"]["heading_rad"] == pytest.approx(radians, abs=1e-2)


def test_path_and_tour_print_the_states_as_understood():
    res = cli("path", "-s", "0,0,90", "-g", "4,0,1.5rad", "-r", "1")
    assert "start: (0, 0), heading 90 deg = 1.570796327 rad" in res.output
    assert "goal:  (4, 0), heading 85.94366927 deg = 1.5 rad" in res.output
    res = cli("tour", "-s", "0,0,90", "-g", "4,0,1.5rad", "-t", "2,2", "-r", "1")
    assert res.exit_code == 0, res.output
    assert "start: (0, 0), heading 90 deg = 1.570796327 rad" in res.output


@pytest.mark.parametrize("field, value", [("start.heading", '"1e15 deg"'),
                                          ("goal.course", '"-1e7 rad"')])
def test_mission_file_refuses_huge_headings(tmp_path, field, value):
    table, key = field.split(".")
    text = GEO_MISSION.format(name="T1")
    old = 'heading = "90 deg"' if table == "start" else 'heading = "270 deg"'
    text = text.replace(old, f"{key} = {value}")
    res = cli("plan", mission(tmp_path, text=text), "--out", tmp_path / "out")
    assert res.exit_code == 2
    assert field in res.output and "reduce it modulo 360" in res.output


# --------------------------------------------------------------------------- exit status

def test_exit_status_is_documented():
    res = cli("--help")
    assert "Exit status: 0 solved" in res.output and "batch only" in res.output


def test_no_path_is_exit_2():
    res = cli("path", "-s", "0,0,0", "-g", "100,0,0", "-r", "1", "--words", "ccc")
    assert res.exit_code == 2 and "no path with words" in res.output


def test_errors_after_parsing_print_the_subcommands_usage():
    res = cli("tour", "-s", "0,0,0", "-g", "4,0,0", "-t", "2,2", "-r", "1",
              "--approach", "1", "--depart", "-2")
    assert res.exit_code == 2
    assert "Usage: main tour [OPTIONS]" in res.output
    assert "approach + depart" in res.output


@pytest.mark.parametrize("args", [["path", "--st\x1b[2J"], ["pa\x1b[31m"],
                                  ["path", "-s", "0,0,\x1b]0;x\x07", "-g", "1,1,1", "-r", "1"]])
def test_click_messages_carry_no_control_characters(args):
    res = cli(*args)
    assert res.exit_code == 2
    assert "\x1b" not in res.output and "\x07" not in res.output
    assert "\\x1b" in res.output


@pytest.mark.parametrize("command", ["path", "tour", "plan", "demo"])
def test_subcommand_help_documents_the_exit_status(command):
    res = cli(command, "--help")
    assert "Exit status: 0 solved" in " ".join(res.output.split())


def test_plan_refuses_an_empty_out(tmp_path):
    res = cli("plan", mission(tmp_path), "--out", "")
    assert res.exit_code == 2 and "--out" in res.output and "empty" in res.output


def test_demo_writes_all_figures_or_none(tmp_path):
    out = tmp_path / "demo"
    (out / "fig1d-all-cost.png").mkdir(parents=True)
    before = listing(tmp_path)
    res = cli("demo", "--out", out)
    assert res.exit_code == 2 and "fig1d-all-cost.png" in res.output
    assert listing(tmp_path) == before
    res = cli("demo", "--out", "/proc/dubtour-demo")
    assert res.exit_code == 2 and "/proc/dubtour-demo" in res.output
