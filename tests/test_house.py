"""House rules of the test suite: no test module solves anything when it is imported (collecting
the suite must stay cheap, and a failing solver must fail a test, not the collection), and the
``slow`` marker is registered while the default run still runs every test (CI runs the default).
"""

from __future__ import annotations

import pathlib
import subprocess
import sys

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent

#: Importing every test module with the solvers replaced by a trap: any call fails the run.
IMPORT_ALL = """
import importlib, pathlib, sys
sys.path.insert(0, {here!r})
import dubtour, dubtour.tour, dubtour.tour_exact, dubtour.mission
from dubtour import _core

calls = []
def trap(name):
    def f(*a, **k):
        calls.append(name)
        raise RuntimeError(name + " called at import time")
    return f
for name in ("tour_solve_one", "tour_solve_many", "shortest", "tables", "tour_evaluate",
             "chain_programme"):
    if hasattr(_core, name):
        setattr(_core, name, trap(name))
for mod, names in ((dubtour, ("solve_tour", "solve_tours", "solve_mission", "shortest_path",
                              "shortest_length")),
                   (dubtour.tour, ("solve_tour", "solve_tours")),
                   (dubtour.mission, ("solve_mission",))):
    for name in names:
        if hasattr(mod, name):
            setattr(mod, name, trap(name))
for path in sorted(pathlib.Path({here!r}).glob("test_*.py")):
    if path.name == "test_house.py":
        continue
    try:
        importlib.import_module(path.stem)
    except Exception as exc:  # a skip (importorskip) is fine; a trapped call is not
        if "at import time" in str(exc):
            print(path.name, exc)
print("CALLS", sorted(set(calls)))
"""


def test_no_test_module_solves_at_import():
    run = subprocess.run([sys.executable, "-c", IMPORT_ALL.format(here=str(HERE))],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "CALLS []" in run.stdout, run.stdout[-2000:]


def test_slow_marker_is_registered_and_the_default_runs_everything():
    conf = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert any(m.startswith("slow:") for m in conf["markers"])
    assert "-m" not in conf["addopts"].split()
    assert "not slow" in (ROOT / "README.md").read_text()
