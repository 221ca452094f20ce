"""Pictures: paths with their turning circles, tours, and the tour cost L(alpha).

matplotlib is imported inside the functions, so importing dubtour never pays for it.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence

import numpy as np

from .path import DubinsPath

_WORD_COLOURS = {"start": "tab:blue", "goal": "tab:green"}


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
    """Write ``fig`` atomically: a temporary file in the same folder, then a rename."""
    filename = os.fspath(filename)
    folder = os.path.dirname(os.path.abspath(filename))
    ext = os.path.splitext(filename)[1].lower()
    fd, tmp = tempfile.mkstemp(prefix=".dubtour-", suffix=ext, dir=folder)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=120, bbox_inches="tight")
        os.replace(tmp, filename)
    except BaseException:
        os.unlink(tmp)
        raise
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
