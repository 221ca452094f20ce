"""The figures can be read: labelled axes with units, every mark in the legend, the direction
of travel, every kind of breakpoint visible, and nothing covering the curve or leaving the frame.

Checked on the drawn matplotlib objects (not by eye): the legend lies outside the axes, each
name's text box inside them and clear of its marker, and every breakpoint kind has its own row
of marks, so kinds at the same heading are all seen.
"""

from __future__ import annotations

import numpy as np
import pytest

import dubtour
from dubtour import plot
from dubtour.demo import SCENARIOS, solve

plt = pytest.importorskip("matplotlib.pyplot")


def _legend_texts(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def _outside(ax):
    """The legend's box does not overlap the axes' box."""
    fig = ax.figure
    fig.canvas.draw()
    box = ax.get_legend().get_window_extent()
    return not box.overlaps(ax.get_window_extent())


def _arrowheads(ax):
    return [c for c in ax.get_children() if type(c).__name__ == "Annotation"
            and c.arrow_patch is not None and c.get_text() == ""]


@pytest.fixture(scope="module")
def e3():
    return solve(SCENARIOS[0], "ccc")


def test_tour_figure(e3):
    fig, ax = plt.subplots()
    plot._draw_tour(ax, e3, unit="km")
    assert ax.get_xlabel() == "x (km)" and ax.get_ylabel() == "y (km)"
    legend = " | ".join(_legend_texts(ax))
    for mark in ("start", "goal", "target", "A: segment entry", "B: segment exit",
                 "direction of travel", "inbound", "outbound", "constraint segment"):
        assert mark in legend, (mark, legend)
    assert _outside(ax)
    # arrowheads along both legs (plus the start and goal heading arrows)
    assert len(_arrowheads(ax)) >= 6
    _names_inside_and_clear(ax, {"A", "B", "T"})
    plt.close(fig)


def _names_inside_and_clear(ax, names):
    fig = ax.figure
    fig.canvas.draw()
    frame = ax.get_window_extent()
    found = set()
    for t in ax.texts:
        if t.get_text() not in names:
            continue
        found.add(t.get_text())
        box = t.get_window_extent()
        assert frame.x0 <= box.x0 and box.x1 <= frame.x1, t.get_text()
        assert frame.y0 <= box.y0 and box.y1 <= frame.y1, t.get_text()
        # the marker at the named point is not under the text
        px, py = ax.transData.transform(t.xy)
        assert not box.contains(px, py), t.get_text()
    assert found == set(names)


def test_cost_figure_shows_every_kind(e3):
    result = solve(SCENARIOS[0], "all")  # wraps, appearances, disappearances, word changes
    kinds = {b.kind for b in result.breakpoints}
    assert {"wrap", "appear", "disappear", "word-change"} <= kinds
    fig, ax = plt.subplots()
    plot._draw_cost(ax, result, unit="km")
    assert "km" in ax.get_ylabel() and "rad" in ax.get_xlabel()
    legend = " | ".join(_legend_texts(ax))
    for kind in kinds:
        assert f"breakpoint: {kind}" in legend
    assert "optimum" in legend
    assert _outside(ax)
    # each kind's marks in a row of its own: same heading, different kinds, different places
    rows = {}
    for line in ax.get_lines():
        label = line.get_label()
        if label.startswith("breakpoint: "):
            ys = set(np.round(line.get_ydata(), 6))
            assert len(ys) == 1
            rows[label] = ys.pop()
    assert len(set(rows.values())) == len(rows) == len(kinds)
    # the marks' strip lies below the curve
    strip_top = max(rows.values()) + 0.03
    lo, hi = ax.get_ylim()
    curve = ax.get_lines()[0].get_ydata()
    assert np.nanmin(curve) > lo + strip_top * (hi - lo)
    plt.close(fig)


def test_mission_figure():
    targets = [dubtour.Target(30, 10, approach=5, name="north-east"),
               dubtour.Target(60, -20, heading=1.0, name="far east"),
               dubtour.Target(-25, -40, window=(3.0, 4.0), name="south-west corner")]
    m = dubtour.solve_mission((0, 0, 0), (0, 0, np.pi), targets, radius=8.0)
    fig, ax = plt.subplots()
    plot._draw_mission(ax, m, unit="m")
    assert ax.get_xlabel() == "x, east (m)" and ax.get_ylabel() == "y, north (m)"
    legend = " | ".join(_legend_texts(ax))
    for mark in ("start", "goal", "targets", "direction of travel", "constraint segments"):
        assert mark in legend
    assert _outside(ax)
    assert len(_arrowheads(ax)) >= 8
    _names_inside_and_clear(ax, {t.name for t in targets})
    plt.close(fig)


def test_path_figure(tmp_path):
    p = dubtour.shortest_path((0, 0, np.pi / 2), (4, 0, -np.pi / 2), 1.0)
    fig, ax = plt.subplots()
    plot.draw_path(ax, p, arrows=p.length / 4)
    assert len(_arrowheads(ax)) == 4
    plt.close(fig)
    plot.plot_path(p, (4, 0, -np.pi / 2), tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 1000


def test_demo_table_states_its_units_and_terms():
    from click.testing import CliRunner

    from dubtour.cli import main

    run = CliRunner().invoke(main, ["demo", "--no-plots"])
    assert run.exit_code == 0, run.output
    text = run.output
    assert "la = 1 km, lb = -0.5 km, r = 1 km" in text
    assert "headings a* in radians" in text and "lengths L in km" in text
    assert "stationary = dL/da = 0" in text
    assert "breakpoint = the optimum is a one-sided limit" in text
