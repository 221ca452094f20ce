"""Rich display: ``_repr_svg_`` of paths, tours and missions is valid SVG showing the path."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

import dubtour
from dubtour import Target, shortest_path, solve_mission, solve_tour

NS = "{http://www.w3.org/2000/svg}"


def _parse(text: str) -> ET.Element:
    root = ET.fromstring(text)
    assert root.tag == NS + "svg"
    assert not list(root.iter(NS + "script")) and "href" not in text  # nothing active or remote
    return root


def _drawn(root: ET.Element) -> list[np.ndarray]:
    return [np.array([[float(v) for v in p.split(",")] for p in line.get("points").split()])
            for line in root.iter(NS + "polyline")]


def _on_path(drawn: list[np.ndarray], world: np.ndarray, tol: float = 0.01) -> None:
    """Every drawn point, mapped back through the picture's scale (read off the bounding
    boxes, north up), lies on the densely sampled world path."""
    pts = np.concatenate(drawn)
    lo_s, hi_s = pts.min(axis=0), pts.max(axis=0)
    lo_w, hi_w = world[:, :2].min(axis=0), world[:, :2].max(axis=0)
    span = float(max(hi_w - lo_w))
    scale = max(hi_s - lo_s) / span
    x = lo_w[0] + (pts[:, 0] - lo_s[0]) / scale
    y = hi_w[1] - (pts[:, 1] - lo_s[1]) / scale
    d = np.hypot(x[:, None] - world[None, :, 0], y[:, None] - world[None, :, 1]).min(axis=1)
    assert d.max() < tol * span


def test_path_svg_is_valid_and_draws_the_path():
    p = shortest_path((0, 0, 0), (2, 4, np.pi), 1.0)
    root = _parse(p._repr_svg_())
    drawn = _drawn(root)
    assert len(drawn) == sum(1 for s in p.segment_lengths if s > 0)
    colours = [line.get("stroke") for line in root.iter(NS + "polyline")]
    assert colours == [dubtour.svg.COLOURS[c] for c in p.word]
    _on_path(drawn, p.sample(p.length / 2000))
    assert len(list(root.iter(NS + "circle"))) == len(p.circles)
    assert p.word in root.find(NS + "title").text


def test_tour_svg_draws_both_legs_the_segment_and_words():
    r = solve_tour((0, 0, np.pi / 2), (0, -1, -np.pi / 2), (0.5, -0.5), 1.0,
                   approach=1.0, depart=-0.5, words="ccc")
    root = _parse(r._repr_svg_())
    drawn = _drawn(root)
    a, b = r.segment
    world = np.concatenate([r.inbound.sample(r.inbound.length / 2000),
                            np.linspace(a, b, 200),
                            r.outbound.sample(r.outbound.length / 2000)])
    _on_path(drawn, world)
    texts = [t.text for t in root.iter(NS + "text")]
    assert r.inbound.word in texts and r.outbound.word in texts
    segment = [line for line in root.iter(NS + "polyline")
               if line.get("stroke") == dubtour.svg.SEGMENT_COLOUR]
    assert len(segment) == 1


def test_mission_svg_names_targets_and_escapes_them():
    m = solve_mission((0, 0, 0), (10, 0, 0),
                      [Target(3, 2, approach=1.0, name="<hill & dale>"), Target(6, -2)], 1.0)
    text = m._repr_svg_()
    root = _parse(text)
    assert "<hill & dale>" in [t.text for t in root.iter(NS + "text")]
    world = np.concatenate([leg.sample(max(leg.length, 1e-9) / 500) for leg in m.legs]
                           + [np.linspace(a, b, 100) for a, b in m.segments])
    _on_path(_drawn(root), world)


@pytest.mark.parametrize("goal", [(0, 0, 0), (1e-9, 0, 0)])
def test_degenerate_paths_still_draw(goal):
    p = shortest_path((0, 0, 0), goal, 1.0)
    _parse(p._repr_svg_())
