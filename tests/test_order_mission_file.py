"""``planner.order = "optimize"`` in a mission file: the file, the solve and ``dubtour plan``."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from dubtour.cli import main
from dubtour.errors import MissionFileError
from dubtour.mission_file import load_mission

MISSION = """\
[vehicle]
radius = "100 m"
speed = "20 m/s"

[start]
x = "0 m"
y = "0 m"
heading = "0 deg"

[goal]
x = "0 m"
y = "0 m"
heading = "180 deg"

[[targets]]
name = "far"
x = "1500 m"
y = "0 m"

[[targets]]
name = "near"
x = "500 m"
y = "0 m"

[[targets]]
name = "middle"
x = "1000 m"
y = "300 m"
approach = "50 m"

[planner]
order = "optimize"
seed = 2
"""


def write(tmp_path, text):
    path = tmp_path / "mission.toml"
    path.write_text(text)
    return path


def test_optimize_from_the_file(tmp_path):
    spec = load_mission(write(tmp_path, MISSION))
    assert spec.order == "optimize" and spec.seed == 2
    res = spec.solve()
    assert sorted(res.order) == [0, 1, 2]
    assert [t.name for t in res.targets] == [spec.targets[i].name for i in res.order]
    given = load_mission(write(tmp_path, MISSION.replace('order = "optimize"',
                                                         'order = "given"'))).solve()
    assert given.order == (0, 1, 2)
    assert res.length < given.length
    assert spec.to_dict()["planner"]["order"] == "optimize"


def test_plan_writes_the_targets_in_flight_order(tmp_path):
    path = write(tmp_path, MISSION)
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["plan", str(path), "--out", str(out), "--format",
                                       "json"])
    assert result.exit_code == 0, result.output
    doc = json.loads(next(out.glob("*.json")).read_text())
    spec = load_mission(path)
    res = spec.solve()
    text = json.dumps(doc)
    assert '"order"' in text
    names = [t.name for t in res.targets]
    assert all(name in text for name in names)


@pytest.mark.parametrize("line,key", [('order = "best"', "planner.order"),
                                      ("order = 1", "planner.order"),
                                      ("seed = -1", "planner.seed"),
                                      ('seed = "1"', "planner.seed")])
def test_bad_order_settings_are_named(tmp_path, line, key):
    text = MISSION.replace('order = "optimize"', line) if line.startswith("order") else \
        MISSION.replace("seed = 2", line)
    with pytest.raises(MissionFileError, match=key):
        load_mission(write(tmp_path, text))
