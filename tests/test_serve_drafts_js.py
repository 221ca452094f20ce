"""The page's draft bookkeeping (static/js/drafts.js), run by Node where it is installed:
the kept routes stay a partition of the targets when one is added or removed, and the held
headings free exactly the dragged target's neighbours in its route.

Skipped without ``node`` (the browser tests drive the same code through the page).
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

NODE = shutil.which("node")
if NODE is None:
    pytest.skip("no node: the browser tests cover drafts.js through the page",
                allow_module_level=True)

DRAFTS = Path(__file__).resolve().parents[1] / "src/dubtour/serve/static/js/drafts.js"


def _run(expr: str):
    """``expr`` evaluated in Node with drafts.js imported as ``d``; its JSON value."""
    script = f"import * as d from {json.dumps(DRAFTS.as_uri())};\n" \
             f"console.log(JSON.stringify({expr}));"
    out = subprocess.run([NODE, "--input-type=module", "-e", script], capture_output=True,
                         text=True, timeout=60, check=True)
    return json.loads(out.stdout)


def test_routes_stay_a_partition_when_targets_come_and_go():
    routes = [[2, 0, 4], [1, 3]]
    for at in range(6):  # a target inserted at every place of the list
        got = _run(f"d.withAdded({json.dumps(routes)}, {at})")
        assert sorted(i for r in got for i in r) == list(range(6))
        # the others keep their order, renumbered
        old = [[j + (j >= at) for j in r] for r in routes]
        assert [[j for j in r if j != at] for r in got] == old
        if at > 0:  # flown right after the target listed before it
            home = next(r for r in got if at - 1 in r)
            assert home[home.index(at - 1) + 1] == at
    for i in range(5):
        got = _run(f"d.withRemoved({json.dumps(routes)}, {i})")
        assert sorted(j for r in got for j in r) == list(range(4))
        assert got == [[j - (j > i) for j in r if j != i] for r in routes]


def test_routes_that_no_longer_fit_are_dropped():
    assert _run("d.fittingRoutes([[1, 0], [2]], 2, 3)") == [[1, 0], [2]]
    assert _run("d.fittingRoutes([[1, 0], [2]], 1, 3)") is None   # a vehicle fewer
    assert _run("d.fittingRoutes([[1, 0], [2]], 2, 4)") is None   # a target more
    assert _run("d.fittingRoutes([[1, 1], [2]], 2, 3)") is None   # not a partition
    assert _run("d.fittingRoutes(null, 1, 3)") is None


def _answer() -> dict:
    # two vehicles: vehicle 0 flies targets 3, 0, 4 (visits 1..3), vehicle 1 flies 1, 2
    rows = [(3, 0, 1), (0, 0, 2), (4, 0, 3), (1, 1, 1), (2, 1, 2)]
    return {"targets": [{"index": i, "vehicle": v, "visit": k, "heading_rad": 0.1 * i}
                        for i, v, k in rows],
            "vehicles": [{"order": [3, 0, 4]}, {"order": [1, 2]}]}


@pytest.mark.parametrize("what, free", [
    ({"target": 0}, {3, 0, 4}),        # the middle of vehicle 0's route: both neighbours
    ({"target": 3}, {3, 0}),           # its first target: one neighbour
    ({"target": 2}, {1, 2}),           # vehicle 1's last target
    ({"vehicle": 0, "end": "start"}, {3}),
    ({"vehicle": 0, "end": "goal"}, {4}),
    ({"vehicle": 1, "end": "start"}, {1, 2}),  # vehicle 1 returns: its start is its goal
])
def test_held_headings_free_the_dragged_handles_neighbours(what, free):
    answer = _answer()
    got = _run(f"d.heldHeadings({json.dumps(answer)}, {json.dumps(what)}, 5, "
               f"(k) => k === 1)")
    for i in range(5):
        assert (got[i] is None) == (i in free), (i, got)
        if got[i] is not None:
            assert got[i] == pytest.approx(0.1 * i)


def test_no_hold_when_the_answer_is_not_for_these_targets():
    assert _run(f"d.heldHeadings({json.dumps(_answer())}, {{target: 0}}, 6, () => false)") \
        is None
