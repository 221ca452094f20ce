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


def draw_state(ax, state: Sequence[float], colour: str, label: str, size: float) -> None:
    """An arrow at (x, y) pointing along the heading."""
    x, y, h = state
    ax.annotate(
        "",
        xy=(x + size * np.cos(h), y + size * np.sin(h)),
        xytext=(x, y),
        arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 2},
    )
    ax.plot([x], [y], "o", color=colour, label=label)


def draw_path(ax, path: DubinsPath, colour: str = "tab:blue", label: str | None = None,
              circles: bool = True) -> None:
    """The path as a line, and optionally its turning circles dashed."""
    pts = path.sample(max(path.length / 400.0, 1e-6 * path.radius))
    ax.plot(pts[:, 0], pts[:, 1], "-", color=colour, lw=2,
            label=label or f"{path.word}  {path.length:.4g}")
    if circles:
        t = np.linspace(0, 2 * np.pi, 181)
        for c in path.circles:
            ax.plot(c.x + c.radius * np.cos(t), c.y + c.radius * np.sin(t), "--",
                    color=colour, lw=0.8, alpha=0.5)
            ax.plot([c.x], [c.y], "+", color=colour, alpha=0.7)


def save_figure(fig, filename: str | os.PathLike) -> None:
    """Write ``fig`` atomically (the format follows the file's suffix) and close it."""
    try:
        with atomic_path(filename) as tmp:
            fig.savefig(tmp, dpi=120, bbox_inches="tight")
    finally:
        _pyplot().close(fig)


def plot_path(path: DubinsPath, goal: Sequence[float], filename, title: str | None = None) -> None:
    """Write a picture of one path: the path, start and goal arrows, turning circles."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 6))
    draw_path(ax, path)
    size = 0.6 * path.radius
    draw_state(ax, path.start, "black", "start", size)
    draw_state(ax, goal, "tab:red", "goal", size)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title or f"{path.word}, length {path.length:.6g} (r = {path.radius:g})")
    save_figure(fig, filename)


def _draw_tour(ax, result, title: str | None = None) -> None:
    p = result.problem
    a, b = result.segment
    size = 0.5 * p.radius
    draw_path(ax, result.inbound, "tab:blue", f"inbound {result.inbound.word}")
    ax.plot([a[0], b[0]], [a[1], b[1]], "-", color="tab:orange", lw=4, alpha=0.8,
            label=f"constraint segment {p.segment_length:.4g}")
    draw_path(ax, result.outbound, "tab:green", f"outbound {result.outbound.word}")
    ax.plot([p.target[0]], [p.target[1]], "*", color="tab:red", ms=14, label="target")
    draw_state(ax, p.start, "black", "start", size)
    draw_state(ax, p.goal, "tab:purple", "goal", size)
    for name, s in (("A", a), ("B", b)):
        ax.annotate(name, (s[0], s[1]), textcoords="offset points", xytext=(6, 6))
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    ax.set_title(title or (f"alpha* = {result.heading:.4f} rad, L = {result.length:.4f} "
                           f"(legs {result.legs_length:.4f}), {result.optimum}"), fontsize=9)


def plot_tour(result, filename, title: str | None = None) -> None:
    """Write a picture of a tour: legs with turning circles, constraint segment, target."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 7))
    _draw_tour(ax, result, title)
    save_figure(fig, filename)


def _draw_cost(ax, result, samples: int = 4000) -> None:
    p = result.problem
    alpha = np.linspace(0.0, 2 * np.pi, samples)
    cost = np.asarray(p.length(alpha), dtype=float)
    # Break the line at jumps so discontinuities show as gaps, not vertical strokes.
    jump = np.abs(np.diff(cost)) > 0.2 * p.radius
    xs = np.insert(alpha, np.nonzero(jump)[0] + 1, np.nan)
    ys = np.insert(cost, np.nonzero(jump)[0] + 1, np.nan)
    ax.plot(xs, ys, "-", color="tab:blue", lw=1.5, label="L(alpha)")
    kinds = {"word-change": ("tab:gray", ":"), "wrap": ("tab:red", "--"),
             "appear": ("tab:green", "--"), "disappear": ("tab:purple", "--")}
    seen = set()
    for bp in result.breakpoints:
        colour, style = kinds.get(bp.kind, ("k", ":"))
        ax.axvline(bp.alpha, color=colour, ls=style, lw=0.8,
                   label=None if bp.kind in seen else f"breakpoint: {bp.kind}")
        seen.add(bp.kind)
    ax.plot([result.heading], [result.length], "o", color="tab:red", ms=8,
            label=f"optimum ({result.optimum}) {result.heading:.4f}, {result.length:.4f}")
    finite = cost[np.isfinite(cost)]
    if finite.size:
        lo, hi = finite.min(), finite.max()
        ax.set_ylim(lo - 0.05 * (hi - lo + 1), hi + 0.05 * (hi - lo + 1))
    ax.set_xlim(0, 2 * np.pi)
    ax.set_xlabel("alpha (rad)")
    ax.set_ylabel("tour length L")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=7)


def plot_cost(result, filename, title: str | None = None, samples: int = 4000) -> None:
    """Write L(alpha) over [0, 2 pi) with the breakpoints and the optimum marked."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    _draw_cost(ax, result, samples)
    ax.set_title(title or f"L(alpha), words {','.join(result.problem.words)}", fontsize=9)
    save_figure(fig, filename)


def _draw_mission(ax, result, title: str | None = None) -> None:
    r = result.radius
    xs = [result.start[0], result.goal[0]] + [t.x for t in result.targets]
    ys = [result.start[1], result.goal[1]] + [t.y for t in result.targets]
    extent = max(np.ptp(xs), np.ptp(ys), 2.0 * r)
    size = max(0.5 * r, 0.03 * extent)  # arrows stay visible when the targets are far apart
    colours = ("tab:blue", "tab:green")
    for i, leg in enumerate(result.legs):
        draw_path(ax, leg, colours[i % 2], "legs (turning circles dashed)" if i == 0 else "_")
    for i, (a, b) in enumerate(result.segments):
        ax.plot([a[0], b[0]], [a[1], b[1]], "-", color="tab:orange", lw=4, alpha=0.8,
                label="constraint segments" if i == 0 else None)
    for i, t in enumerate(result.targets):
        ax.plot([t.x], [t.y], "*", color="tab:red", ms=14, label="targets" if i == 0 else None)
        ax.annotate(t.name or f"T{i + 1}", (t.x, t.y), textcoords="offset points",
                    xytext=(7, 7), fontsize=9, color="tab:red")
    draw_state(ax, result.start, "black", "start", size)
    draw_state(ax, result.goal, "tab:purple", "goal", size)
    ax.set_aspect("equal")
    ax.set_xlabel("x (east)")
    ax.set_ylabel("y (north)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    n = len(result.targets)
    ax.set_title(title or (f"{n} target{'s' if n != 1 else ''}: L = {result.length:.6g} "
                           f"(legs {result.legs_length:.6g}), r = {r:g}"), fontsize=9)


def plot_mission(result, filename, title: str | None = None) -> None:
    """Write a picture of a mission: every leg with its turning circles, the constraint
    segments, the targets labelled with their names, start and goal."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 8))
    _draw_mission(ax, result, title)
    save_figure(fig, filename)
