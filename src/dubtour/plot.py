"""Pictures: paths with their turning circles, tours, and the tour cost L(alpha).

matplotlib is imported inside the functions, so importing dubtour never pays for it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from .atomic import atomic_path
from .path import DubinsPath


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: Axis text when a picture's length unit is not known: positions are in the radius's unit.
UNIT = "units of r"


def _axes_labels(ax, unit: str | None, mission: bool = False) -> None:
    unit = unit or UNIT
    ax.set_xlabel(f"x, east ({unit})" if mission else f"x ({unit})")
    ax.set_ylabel(f"y, north ({unit})" if mission else f"y ({unit})")


def _legend_outside(ax, **kw) -> None:
    """The legend beside the axes (right), where it can cover nothing that is drawn."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=8,
              **kw)


def draw_state(ax, state: Sequence[float], colour: str, label: str, size: float) -> None:
    """An arrow at (x, y) pointing along the heading."""
    x, y, h = state
    ax.annotate(
        "",
        xy=(x + size * np.cos(h), y + size * np.sin(h)),
        xytext=(x, y),
        arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 2},
    )
    ax.plot([x], [y], "o", color=colour, label=label, zorder=5)


def draw_arrows(ax, pts: np.ndarray, colour: str, every: float) -> None:
    """Arrowheads along a polyline (K, 2+), one each ``every`` of its length (at least one,
    in the middle), pointing the way it is flown."""
    if pts.shape[0] < 2:
        return
    step = np.hypot(*np.diff(pts[:, :2], axis=0).T)
    along = np.concatenate([[0.0], np.cumsum(step)])
    total = along[-1]
    if total <= 0:
        return
    count = max(1, round(total / every))
    for f in (np.arange(count) + 0.5) / count:
        i = int(np.clip(np.searchsorted(along, f * total), 1, pts.shape[0] - 1))
        ax.annotate("", xy=tuple(pts[i, :2]), xytext=tuple(pts[i - 1, :2]),
                    arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 0,
                                "mutation_scale": 14, "shrinkA": 0, "shrinkB": 0})


def direction_legend(ax, colour: str = "0.3") -> None:
    """A legend entry for the arrowheads drawn by :func:`draw_arrows`."""
    ax.plot([], [], ls="none", marker=">", color=colour, label="direction of travel")


def draw_path(ax, path: DubinsPath, colour: str = "tab:blue", label: str | None = None,
              circles: bool = True, arrows: float | None = None) -> None:
    """The path as a line, and optionally its turning circles dashed and arrowheads (one each
    ``arrows`` of length) showing the direction of travel."""
    pts = path.sample(max(path.length / 400.0, 1e-6 * path.radius))
    ax.plot(pts[:, 0], pts[:, 1], "-", color=colour, lw=2,
            label=label or f"{path.word}  {path.length:.4g}")
    if arrows:
        draw_arrows(ax, pts, colour, arrows)
    if circles:
        t = np.linspace(0, 2 * np.pi, 181)
        for c in path.circles:
            ax.plot(c.x + c.radius * np.cos(t), c.y + c.radius * np.sin(t), "--",
                    color=colour, lw=0.8, alpha=0.5)
            ax.plot([c.x], [c.y], "+", color=colour, alpha=0.7)


def label_point(ax, text: str, xy, away, colour: str = "black", gap: float = 9.0):
    """``text`` beside the point ``xy``, ``gap`` points from it in the direction ``away``
    (a vector; e.g. from the picture's centre), aligned so that it never covers the point."""
    d = np.asarray(away, dtype=float)
    n = float(np.hypot(*d))
    d = d / n if n > 0 else np.array([1.0, 1.0]) / np.sqrt(2.0)
    return ax.annotate(
        text, tuple(xy), textcoords="offset points", xytext=(gap * d[0], gap * d[1]),
        ha="left" if d[0] > 0.3 else ("right" if d[0] < -0.3 else "center"),
        va="bottom" if d[1] > 0.3 else ("top" if d[1] < -0.3 else "center"),
        fontsize=9, color=colour, zorder=6,
        bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.75})


def keep_inside(ax, texts) -> None:
    """Widen the axes' limits until every text in ``texts`` lies inside them."""
    fig = ax.figure
    for _ in range(3):
        fig.canvas.draw()
        inv = ax.transData.inverted()
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        nx0, nx1, ny0, ny1 = x0, x1, y0, y1
        for t in texts:
            (a, b), (c, d) = inv.transform(t.get_window_extent().get_points())
            nx0, nx1, ny0, ny1 = min(nx0, a), max(nx1, c), min(ny0, b), max(ny1, d)
        if (nx0, nx1, ny0, ny1) == (x0, x1, y0, y1):
            return
        pad_x, pad_y = 0.02 * (nx1 - nx0), 0.02 * (ny1 - ny0)
        ax.set_xlim(nx0 - (pad_x if nx0 < x0 else 0), nx1 + (pad_x if nx1 > x1 else 0))
        ax.set_ylim(ny0 - (pad_y if ny0 < y0 else 0), ny1 + (pad_y if ny1 > y1 else 0))


def save_figure(fig, filename: str | os.PathLike) -> None:
    """Write ``fig`` atomically (the format follows the file's suffix) and close it."""
    try:
        with atomic_path(filename) as tmp:
            fig.savefig(tmp, dpi=120, bbox_inches="tight")
    finally:
        _pyplot().close(fig)


def plot_path(path: DubinsPath, goal: Sequence[float], filename, title: str | None = None,
              unit: str | None = None) -> None:
    """Write a picture of one path: the path, start and goal arrows, turning circles.
    ``unit``: the length unit for the axes (default: the radius's unit, unnamed)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 6))
    draw_path(ax, path, label=f"path {path.word}, length {path.length:.4g}",
              arrows=max(path.length / 4.0, 1e-9))
    size = 0.6 * path.radius
    draw_state(ax, path.start, "black", "start (arrow: heading)", size)
    draw_state(ax, goal, "tab:red", "goal (arrow: heading)", size)
    ax.plot([], [], "--", color="tab:blue", lw=0.8, alpha=0.5, label="turning circles")
    direction_legend(ax, "tab:blue")
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    _axes_labels(ax, unit)
    _legend_outside(ax)
    ax.set_title(title or f"{path.word}, length {path.length:.6g} (r = {path.radius:g})")
    save_figure(fig, filename)


def _draw_tour(ax, result, title: str | None = None, unit: str | None = None) -> None:
    p = result.problem
    a, b = result.segment
    size = 0.5 * p.radius
    every = max(result.length / 10.0, 1e-9)
    draw_path(ax, result.inbound, "tab:blue", f"inbound leg {result.inbound.word}",
              arrows=every)
    ax.plot([a[0], b[0]], [a[1], b[1]], "-", color="tab:orange", lw=4, alpha=0.8,
            label=f"constraint segment A-B, {p.segment_length:.4g}")
    if p.segment_length > 0:
        draw_arrows(ax, np.array([a[:2], b[:2]]), "tab:orange", 2 * p.segment_length)
    draw_path(ax, result.outbound, "tab:green", f"outbound leg {result.outbound.word}",
              arrows=every)
    ax.plot([], [], "--", color="0.4", lw=0.8, label="turning circles (+ centres)")
    direction_legend(ax)
    ax.plot([p.target[0]], [p.target[1]], "*", color="tab:red", ms=14, label="target T",
            zorder=5)
    draw_state(ax, p.start, "black", "start (arrow: heading)", size)
    draw_state(ax, p.goal, "tab:purple", "goal (arrow: heading)", size)
    ax.plot([a[0]], [a[1]], "s", color="tab:orange", mec="black", ms=7, zorder=6,
            label=f"A: segment entry, {_before_after(-p.approach)} T")
    ax.plot([b[0]], [b[1]], "D", color="tab:orange", mec="black", ms=6, zorder=6,
            label=f"B: segment exit, {_before_after(p.depart)} T")
    # names beside A and B, off the segment (perpendicular to it, on opposite sides)
    normal = np.array([-np.sin(result.heading), np.cos(result.heading)])
    texts = [label_point(ax, "A", a[:2], normal), label_point(ax, "B", b[:2], -normal),
             label_point(ax, "T", p.target, normal if p.approach else -normal, "tab:red")]
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    _axes_labels(ax, unit)
    _legend_outside(ax)
    ax.set_title(title or (f"alpha* = {result.heading:.4f} rad, L = {result.length:.4f} "
                           f"(legs {result.legs_length:.4f}), {result.optimum}"), fontsize=9)
    keep_inside(ax, texts)


def _before_after(offset: float) -> str:
    return f"{abs(offset):g} {'after' if offset >= 0 else 'before'}"


def plot_tour(result, filename, title: str | None = None, unit: str | None = None) -> None:
    """Write a picture of a tour: legs with turning circles and the direction of travel, the
    constraint segment A-B, the target. ``unit``: the length unit for the axes."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 7))
    _draw_tour(ax, result, title, unit)
    save_figure(fig, filename)


#: How each kind of breakpoint is drawn: colour, line style, marker of its row in the strip
#: at the bottom (one row a kind, so that kinds at the same heading all show).
BREAKPOINT_STYLE = {"wrap": ("tab:red", "--", "v"), "appear": ("tab:green", "-.", "^"),
                    "disappear": ("tab:purple", (0, (5, 2, 1, 2)), "x"),
                    "word-change": ("0.45", ":", "|")}


def _draw_cost(ax, result, samples: int = 4000, unit: str | None = None) -> None:
    from matplotlib.transforms import blended_transform_factory

    p = result.problem
    alpha = np.linspace(0.0, 2 * np.pi, samples)
    cost = np.asarray(p.length(alpha), dtype=float)
    # Break the line at jumps so discontinuities show as gaps, not vertical strokes.
    jump = np.abs(np.diff(cost)) > 0.2 * p.radius
    xs = np.insert(alpha, np.nonzero(jump)[0] + 1, np.nan)
    ys = np.insert(cost, np.nonzero(jump)[0] + 1, np.nan)
    ax.plot(xs, ys, "-", color="tab:blue", lw=1.5, label="L(alpha), total tour length",
            zorder=3)
    strip = blended_transform_factory(ax.transData, ax.transAxes)
    kinds = [k for k in BREAKPOINT_STYLE if any(b.kind == k for b in result.breakpoints)]
    for row, kind in enumerate(kinds):
        colour, style, marker = BREAKPOINT_STYLE[kind]
        at = np.array([b.alpha for b in result.breakpoints if b.kind == kind])
        for x in at:
            ax.axvline(x, color=colour, ls=style, lw=0.9, alpha=0.8, zorder=1)
        # a row of the strip for this kind: seen even where other kinds share the heading
        ax.plot(at, np.full(at.shape, 0.03 + 0.045 * row), ls="none", marker=marker, ms=7,
                mew=2 if marker in "|x" else 1, color=colour, transform=strip, clip_on=False,
                zorder=4, label=f"breakpoint: {kind} ({at.size})")
    ax.plot([result.heading], [result.length], "o", color="tab:red", ms=8, zorder=5,
            label=f"optimum ({result.optimum}): alpha* = {result.heading:.4f}, "
                  f"L = {result.length:.4f}")
    finite = cost[np.isfinite(cost)]
    if finite.size:
        lo, hi = finite.min(), finite.max()
        span = hi - lo + 1e-9 * (1 + hi)
        # room below the curve for the strip of breakpoint marks
        ax.set_ylim(lo - (0.06 + 0.05 * len(kinds)) * span, hi + 0.05 * span)
    ax.set_xlim(0, 2 * np.pi)
    ax.set_xticks(np.arange(5) * np.pi / 2, ["0", "\u03c0/2", "\u03c0", "3\u03c0/2", "2\u03c0"])
    ax.set_xlabel("alpha: heading of the constraint segment (rad, counter-clockwise from +x)")
    ax.set_ylabel(f"tour length L ({unit or UNIT})")
    ax.grid(True, alpha=0.3)
    _legend_outside(ax)


def plot_cost(result, filename, title: str | None = None, samples: int = 4000,
              unit: str | None = None) -> None:
    """Write L(alpha) over [0, 2 pi) with the breakpoints and the optimum marked."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    _draw_cost(ax, result, samples, unit)
    ax.set_title(title or f"L(alpha), words {','.join(result.problem.words)}", fontsize=9)
    save_figure(fig, filename)


#: Fill and edge of a disk target's footprint, and the colour of its pass point.
DISK_FILL = ("tab:red", 0.08)
DISK_EDGE = ("tab:red", 0.45)
PASS_COLOUR = "tab:red"


def draw_disks(ax, result) -> None:
    """Each disk target (``within > 0``) of a mission as a light circle of radius ``within``
    round its centre, and the point where the tour passes it (:attr:`MissionResult.passes`)
    as a white dot ringed in red."""
    from matplotlib.patches import Circle

    flight = result.flight_passes
    disks = [(t, None if flight is None else flight[k])
             for k, t in enumerate(result.targets) if float(t.within) > 0]
    for k, (t, pas) in enumerate(disks):
        ax.add_patch(Circle((t.x, t.y), float(t.within), facecolor=DISK_FILL[0],
                            alpha=DISK_FILL[1], edgecolor="none", zorder=0,
                            label="disk targets (seen from within)" if k == 0 else None))
        ax.add_patch(Circle((t.x, t.y), float(t.within), fill=False, edgecolor=DISK_EDGE[0],
                            alpha=DISK_EDGE[1], lw=0.8, zorder=1))
        if pas is not None:
            ax.plot([pas[0]], [pas[1]], "o", mfc="white", mec=PASS_COLOUR, mew=1.5, ms=7,
                    zorder=6, label="pass points" if k == 0 else None)


def _draw_mission(ax, result, title: str | None = None, unit: str | None = None) -> None:
    r = result.radius
    xs = [result.start[0], result.goal[0]] + [t.x for t in result.targets]
    ys = [result.start[1], result.goal[1]] + [t.y for t in result.targets]
    centre = np.array([np.mean(xs), np.mean(ys)])
    for t in result.targets:  # a disk's whole footprint counts in the picture's extent
        xs += [t.x - t.within, t.x + t.within]
        ys += [t.y - t.within, t.y + t.within]
    extent = max(np.ptp(xs), np.ptp(ys), 2.0 * r)
    size = max(0.5 * r, 0.06 * extent)  # arrows stay visible when the targets are far apart
    every = max(extent / 4.0, 1e-9)
    colours = ("tab:blue", "tab:green")
    for i, leg in enumerate(result.legs):
        draw_path(ax, leg, colours[i % 2], "legs (alternating colours)" if i == 0 else "_",
                  arrows=every)
    ax.plot([], [], "--", color="0.4", lw=0.8, label="turning circles (+ centres)")
    direction_legend(ax)
    drawn = [(a, b) for a, b in result.segments if np.hypot(*(b[:2] - a[:2])) > 0]
    for i, (a, b) in enumerate(drawn):  # (a disk or a point without one has none)
        ax.plot([a[0], b[0]], [a[1], b[1]], "-", color="tab:orange", lw=4, alpha=0.8,
                label="constraint segments" if i == 0 else None)
    draw_disks(ax, result)
    texts = []
    for i, t in enumerate(result.targets):
        ax.plot([t.x], [t.y], "*", color="tab:red", ms=14 if t.within == 0 else 9,
                label="targets" if i == 0 else None, zorder=5)
        # the name outward from the picture's centre, clear of the marker
        texts.append(label_point(ax, t.name or f"T{i + 1}", (t.x, t.y),
                                 np.array([t.x, t.y]) - centre, "tab:red", gap=10.0))
    draw_state(ax, result.start, "black", "start (arrow: heading)", size)
    draw_state(ax, result.goal, "tab:purple", "goal (arrow: heading)", size)
    ax.set_aspect("equal")
    _axes_labels(ax, unit, mission=True)
    ax.grid(True, alpha=0.3)
    _legend_outside(ax)
    n = len(result.targets)
    ax.set_title(title or (f"{n} target{'s' if n != 1 else ''}: L = {result.length:.6g} "
                           f"(legs {result.legs_length:.6g}), r = {r:g}"), fontsize=9)
    keep_inside(ax, texts)


def plot_mission(result, filename, title: str | None = None, unit: str | None = None) -> None:
    """Write a picture of a mission: every leg with its turning circles and the direction of
    travel, the constraint segments, the targets labelled with their names, start and goal;
    each disk target's footprint (a light circle) and the point where the tour passes it.
    ``unit``: the length unit for the axes (`dubtour plan` gives "m": a mission file's local
    frame is in metres)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 8))
    _draw_mission(ax, result, title, unit)
    save_figure(fig, filename)
