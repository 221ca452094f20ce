"""Small SVG pictures of paths, tours and missions, for rich display in Jupyter.

:class:`~dubtour.path.DubinsPath`, :class:`~dubtour.tour.TourResult` and
:class:`~dubtour.mission.MissionResult` have a ``_repr_svg_`` method that calls the functions
here, so a result shows as a picture in a notebook without a plotting call. The pictures are
plain SVG 1.1 text (no script, no external reference), drawn with north up and equal scales:
each leg coloured by turn (left blue, right red, straight grey), its turning circles dashed,
the constraint segments thick orange, targets as diamonds, start and goal as arrows; a disk
target's footprint as a light circle of its radius ``within`` (class ``disk``) and the point
where the tour passes it as a small ringed dot (class ``pass``).

>>> import numpy as np
>>> from dubtour import shortest_path
>>> text = path_svg(shortest_path((0, 0, 0), (0, 2, np.pi), 1.0))
>>> text.startswith("<svg"), "<title>LSL  length 3.14159" in text
(True, True)
"""

from __future__ import annotations

import math
from html import escape
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .mission import MissionResult
    from .path import DubinsPath
    from .tour import TourResult

#: Stroke colour of each kind of segment.
COLOURS = {"L": "#1f5fbf", "R": "#c0392b", "S": "#555555"}
SEGMENT_COLOUR = "#e67e22"
START_COLOUR = "#2e8b57"
GOAL_COLOUR = "#8e44ad"
DISK_COLOUR = "#c0392b"

_POINTS_PER_LEG = 120


class _Picture:
    """World-coordinate items collected first, then scaled into one SVG (north up)."""

    def __init__(self) -> None:
        self.lines: list[tuple[np.ndarray, str, float, str]] = []
        self.circles: list[tuple[float, float, float]] = []
        self.arrows: list[tuple[float, float, float, str]] = []
        self.marks: list[tuple[float, float, str]] = []
        self.disks: list[tuple[float, float, float]] = []
        self.passes: list[tuple[float, float]] = []
        self.labels: list[tuple[float, float, str]] = []
        self.extent: list[tuple[float, float]] = []

    def line(self, xy: np.ndarray, colour: str, width: float = 2.0, dash: str = "") -> None:
        self.lines.append((np.asarray(xy, dtype=float), colour, width, dash))
        self.extent += [(float(x), float(y)) for x, y in xy]

    def leg(self, path: DubinsPath, label: bool = True) -> None:
        """One Dubins path: its three segments coloured by turn, its turning circles."""
        lengths = path.segment_lengths
        bounds = np.concatenate([[0.0], np.cumsum(lengths)])
        for k, kind in enumerate(path.word):
            if lengths[k] <= 0.0:
                continue
            count = 2 if kind == "S" else max(
                3, int(_POINTS_PER_LEG * lengths[k] / max(path.length, 1e-300)))
            s = np.linspace(bounds[k], bounds[k + 1], count)
            self.line(path.state_at(s)[:, :2], COLOURS[kind])
        for c in path.circles:
            self.circles.append((c.x, c.y, c.radius))
            self.extent += [(c.x - c.radius, c.y - c.radius), (c.x + c.radius, c.y + c.radius)]
        if label and path.length > 0.0:
            x, y, _ = path.state_at(0.5 * path.length)
            self.labels.append((float(x), float(y), path.word))
        if path.length == 0.0:
            self.extent.append(path.start[:2])

    def segment(self, a, b) -> None:
        self.line(np.array([a[:2], b[:2]], dtype=float), SEGMENT_COLOUR, 4.0)

    def arrow(self, state, colour: str) -> None:
        x, y, h = (float(v) for v in state[:3])
        self.arrows.append((x, y, h, colour))
        self.extent.append((x, y))

    def mark(self, x: float, y: float, name: str = "") -> None:
        self.marks.append((float(x), float(y), name))
        self.extent.append((float(x), float(y)))

    def disk(self, x: float, y: float, within: float, pas=None) -> None:
        """A disk target's footprint round (x, y), and its pass point ``pas`` if given."""
        self.disks.append((float(x), float(y), float(within)))
        self.extent += [(x - within, y - within), (x + within, y + within)]
        if pas is not None:
            self.passes.append((float(pas[0]), float(pas[1])))

    def render(self, title: str, width: int = 480, height: int = 360) -> str:
        pts = np.array(self.extent, dtype=float).reshape(-1, 2)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        span = float(max(hi[0] - lo[0], hi[1] - lo[1], 1e-12))
        margin, top = 16.0, 28.0
        scale = min((width - 2 * margin) / max(hi[0] - lo[0], span * 1e-3),
                    (height - margin - top) / max(hi[1] - lo[1], span * 1e-3))
        cx, cy = 0.5 * (lo + hi)

        def at(x, y):
            return (0.5 * width + (x - cx) * scale,
                    top + 0.5 * (height - margin - top) - (y - cy) * scale)

        def num(v: float) -> str:
            return f"{v:.2f}".rstrip("0").rstrip(".")

        out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
               f'viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="12">',
               f"<title>{escape(title)}</title>",
               f'<rect width="{width}" height="{height}" fill="white"/>']
        for x, y, r in self.disks:
            sx, sy = at(x, y)
            out.append(f'<circle class="disk" cx="{num(sx)}" cy="{num(sy)}" '
                       f'r="{num(r * scale)}" fill="{DISK_COLOUR}" fill-opacity="0.08" '
                       f'stroke="{DISK_COLOUR}" stroke-opacity="0.45"/>')
        for x, y, r in self.circles:
            sx, sy = at(x, y)
            out.append(f'<circle cx="{num(sx)}" cy="{num(sy)}" r="{num(r * scale)}" '
                       f'fill="none" stroke="#bbbbbb" stroke-dasharray="4 3"/>')
        for xy, colour, w, dash in self.lines:
            coords = " ".join(f"{num(sx)},{num(sy)}" for sx, sy in (at(x, y) for x, y in xy))
            extra = f' stroke-dasharray="{dash}"' if dash else ""
            out.append(f'<polyline class="path" points="{coords}" fill="none" '
                       f'stroke="{colour}" stroke-width="{w:g}" stroke-linejoin="round"'
                       f'{extra}/>')
        for x, y, name in self.marks:
            sx, sy = at(x, y)
            out.append(f'<path d="M{num(sx)} {num(sy - 6)}l6 6l-6 6l-6 -6z" fill="#f1c40f" '
                       f'stroke="black"/>')
            if name:
                out.append(f'<text x="{num(sx + 8)}" y="{num(sy - 6)}">{escape(name)}</text>')
        for x, y in self.passes:
            sx, sy = at(x, y)
            out.append(f'<circle class="pass" cx="{num(sx)}" cy="{num(sy)}" r="4" '
                       f'fill="white" stroke="{DISK_COLOUR}" stroke-width="2"/>')
        for x, y, h, colour in self.arrows:
            sx, sy = at(x, y)
            dx, dy = math.cos(h), -math.sin(h)
            tip = (sx + 14 * dx, sy + 14 * dy)
            left = (sx - 5 * dy, sy + 5 * dx)
            right = (sx + 5 * dy, sy - 5 * dx)
            out.append(f'<path d="M{num(left[0])} {num(left[1])}L{num(tip[0])} {num(tip[1])}'
                       f'L{num(right[0])} {num(right[1])}z" fill="{colour}"/>')
        for x, y, text in self.labels:
            sx, sy = at(x, y)
            out.append(f'<text x="{num(sx + 4)}" y="{num(sy - 4)}" fill="#333333">'
                       f"{escape(text)}</text>")
        out.append(f'<text x="8" y="18" font-size="13">{escape(title)}</text>')
        out.append("</svg>")
        return "\n".join(out)


def path_svg(path: DubinsPath, width: int = 480, height: int = 360) -> str:
    """An SVG picture of one Dubins path: its segments, turning circles, start and end.

    >>> import numpy as np, xml.etree.ElementTree as ET
    >>> from dubtour import shortest_path
    >>> ET.fromstring(path_svg(shortest_path((0, 0, 0), (0, 2, np.pi), 1.0))).tag
    '{http://www.w3.org/2000/svg}svg'
    """
    pic = _Picture()
    pic.leg(path, label=False)
    pic.arrow(path.start, START_COLOUR)
    pic.arrow(path.end, GOAL_COLOUR)
    return pic.render(f"{path.word}  length {path.length:.6g}  (radius {path.radius:g})",
                      width, height)


def tour_svg(result: TourResult, width: int = 480, height: int = 360) -> str:
    """An SVG picture of a single-target tour: both legs with their words, the constraint
    segment, the target, start and goal.

    >>> import numpy as np, xml.etree.ElementTree as ET
    >>> from dubtour import solve_tour
    >>> r = solve_tour((0, 0, np.pi / 2), (0, -1, -np.pi / 2), (0.5, -0.5), 1.0,
    ...                approach=1.0, depart=-0.5, words="ccc")
    >>> len(ET.fromstring(tour_svg(r)).findall(".//{http://www.w3.org/2000/svg}polyline")) > 2
    True
    """
    p = result.problem
    pic = _Picture()
    pic.leg(result.inbound)
    pic.leg(result.outbound)
    a, b = result.segment
    pic.segment(a, b)
    pic.mark(*p.target)
    pic.arrow(p.start, START_COLOUR)
    pic.arrow(p.goal, GOAL_COLOUR)
    return pic.render(
        f"{result.inbound.word} + {result.outbound.word}  L = {result.length:.6g}  "
        f"alpha* = {result.heading_deg:.2f} deg ({result.optimum})", width, height)


def mission_svg(result: MissionResult, width: int = 560, height: int = 420) -> str:
    """An SVG picture of a mission: every leg with its word, every constraint segment, the
    targets with their names, start and goal; each disk target's footprint and pass point.

    >>> import xml.etree.ElementTree as ET
    >>> from dubtour import Target, solve_mission
    >>> m = solve_mission((0, 0, 0), (10, 0, 0),
    ...                   [Target(3, 2, name="hill"), Target(6, -2, name="mast")], 1.0)
    >>> svg = ET.fromstring(mission_svg(m))
    >>> [t.text for t in svg.iter("{http://www.w3.org/2000/svg}text")][:2]
    ['hill', 'mast']
    """
    pic = _Picture()
    for leg in result.legs:
        pic.leg(leg)
    for a, b in result.segments:
        if np.hypot(*(np.asarray(b[:2]) - np.asarray(a[:2]))) > 0.0:
            pic.segment(a, b)
    flight = result.flight_passes
    for k, t in enumerate(result.targets):
        if float(t.within) > 0:
            pic.disk(t.x, t.y, float(t.within), None if flight is None else flight[k])
        pic.mark(t.x, t.y, t.name)
    pic.arrow(result.start, START_COLOUR)
    pic.arrow(result.goal, GOAL_COLOUR)
    n = len(result.targets)
    return pic.render(f"{n} target{'s' if n != 1 else ''}  length {result.length:.6g}",
                      width, height)
