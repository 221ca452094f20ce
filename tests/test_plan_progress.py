"""Long missions say what they are doing (issue 11: no output for minutes on 10^5 targets)."""

from __future__ import annotations

import numpy as np
from click.testing import CliRunner

import dubtour
from dubtour.cli import PROGRESS_TARGETS, main


def test_solve_mission_reports_each_step():
    seen: list[str] = []
    targets = [dubtour.Target(3.0 * i, 2.0 * (i % 2)) for i in range(6)]
    m = dubtour.solve_mission((0, 0, 0), (20, 0, 0), targets, 1.0, progress=seen.append)
    assert any(line.startswith("programme over 6 targets") for line in seen)
    sweeps = [float(line.rsplit(" ", 1)[1]) for line in seen
              if line.startswith("block descent")]
    assert sweeps  # the best length reported is the mission's (up to the knife-edge moves)
    assert abs(min(sweeps) - m.length) <= 1e-4 * len(targets) * (1 + m.length)


def test_plan_prints_progress_for_a_large_mission(tmp_path):
    rng = np.random.default_rng(0)
    xy = rng.uniform(0, 40 * np.sqrt(PROGRESS_TARGETS), (PROGRESS_TARGETS, 2))
    rows = "\n".join(f'[[targets]]\nx = "{x:.1f} m"\ny = "{y:.1f} m"' for x, y in xy)
    mission = tmp_path / "big.toml"
    mission.write_text('[vehicle]\nradius = "10 m"\n[start]\nx = "0 m"\ny = "0 m"\n'
                       'heading = "0 deg"\n[goal]\nx = "0 m"\ny = "0 m"\nheading = "0 deg"\n'
                       '[planner]\nsamples = 8\n' + rows + "\n")
    res = CliRunner().invoke(main, ["plan", str(mission), "--format", "json", "--out",
                                    str(tmp_path / "out")])
    assert res.exit_code == 0, res.output
    lines = [line for line in res.stderr.splitlines() if line.startswith("plan:")]
    assert lines[0] == f"plan: {PROGRESS_TARGETS} targets; this takes a while"
    assert any("programme over" in line for line in lines)
    assert any("block descent" in line for line in lines)


def test_order_search_reports_each_step():
    # the steps are the search's own: the sampled order, the chain on it, the bound
    seen: list[str] = []
    rng = np.random.default_rng(1)
    targets = [dubtour.Target(*rng.uniform(0.0, 30.0, 2)) for _ in range(12)]
    m = dubtour.solve_mission((0, 0, 0), None, targets, 1.0, order="optimize",
                              progress=seen.append)
    assert seen[0].startswith("order: 12 targets, 32 headings each; LKH-3")
    tours = [float(line.rsplit(" ", 1)[1]) for line in seen if " tour " in line]
    # every reported tour is one the search had; the answer is the best of them
    assert tours and abs(min(tours) - m.length) <= 1e-8 * m.length
    assert seen[-1] == "order: lower bound"
