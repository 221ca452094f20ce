"""The ``dubtour`` command line. It parses, calls the library and prints; it knows no geometry.

Headings on the command line are in degrees unless they end in ``rad``.
"""

from __future__ import annotations

import json
import math
import os
import sys

import click

from . import __version__
from .dubins import candidate_lengths
from .errors import DubtourError
from .path import shortest_path
from .tour import METHODS, solve_tour
from .words import WORDS, parse_words

PLOT_SUFFIXES = (".png", ".svg", ".pdf")


def parse_angle(text: str, field: str) -> float:
    """Degrees by default; a ``rad`` suffix means radians, a ``deg`` suffix degrees."""
    t = text.strip().lower()
    try:
        if t.endswith("rad"):
            value = float(t[:-3])
        else:
            value = math.radians(float(t[:-3] if t.endswith("deg") else t))
    except ValueError:
        raise click.BadParameter(
            f"heading {text!r} is not a number (degrees, or radians with a 'rad' suffix)",
            param_hint=field,
        ) from None
    if not math.isfinite(value):
        raise click.BadParameter(f"heading {text!r} is not finite", param_hint=field)
    return value


def parse_numbers(text: str, field: str, count: int) -> list[float]:
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != count:
        shape = "X,Y,H" if count == 3 else "X,Y"
        raise click.BadParameter(f"expected {shape}, got {text!r}", param_hint=field)
    out = []
    for name, p in zip("XY", parts[:2], strict=True):
        try:
            v = float(p)
        except ValueError:
            raise click.BadParameter(f"{name} = {p!r} is not a number in {text!r}",
                                     param_hint=field) from None
        if not math.isfinite(v):
            raise click.BadParameter(f"{name} = {p!r} is not finite in {text!r}",
                                     param_hint=field)
        out.append(v)
    if count == 3:
        out.append(parse_angle(parts[2], field))
    return out


class StateType(click.ParamType):
    name = "X,Y,H"

    def convert(self, value, param, ctx):
        if isinstance(value, list):
            return value
        return parse_numbers(value, f"--{param.name}" if param else "state", 3)


class PointType(click.ParamType):
    name = "X,Y"

    def convert(self, value, param, ctx):
        if isinstance(value, list):
            return value
        return parse_numbers(value, f"--{param.name}" if param else "point", 2)


def _positive(ctx, param, value):
    if value is not None and not (math.isfinite(value) and value > 0):
        raise click.BadParameter(f"must be a positive finite number, got {value!r}")
    return value


def _words(ctx, param, value):
    try:
        parse_words(value)
    except DubtourError as exc:
        raise click.BadParameter(str(exc).removeprefix("words: ")) from None
    return value


def check_output(path: str | None, field: str, suffixes: tuple[str, ...]) -> None:
    """Refuse an output file before any work: wrong suffix or a folder that does not exist."""
    if path is None:
        return
    if os.path.splitext(path)[1].lower() not in suffixes:
        raise click.BadParameter(
            f"{path!r} must end in one of {', '.join(suffixes)}", param_hint=field
        )
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise click.BadParameter(f"folder {folder!r} does not exist", param_hint=field)


STATE = StateType()
POINT = PointType()
words_option = click.option(
    "--words", default="all", show_default=True, callback=_words,
    help="Allowed words: all, csc, ccc, or a comma list such as LSL,RSR.",
)
radius_option = click.option(
    "--radius", "-r", type=float, required=True, callback=_positive,
    help="Minimum turning radius, in the unit of the positions.",
)


class _Group(click.Group):
    """Turns the library's input errors into clean usage errors (message, exit status 2)."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except DubtourError as exc:
            raise click.UsageError(str(exc), ctx) from None


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="dubtour")
def main() -> None:
    """Shortest Dubins paths and optimal target touring for fixed-wing UAVs.

    Positions are in any one length unit (the radius uses the same one). Headings are in
    degrees counter-clockwise from +x (east); append 'rad' for radians, e.g. 1.5708rad.
    """


@main.command()
@click.option("--start", "-s", type=STATE, required=True, help="Start state X,Y,H.")
@click.option("--goal", "-g", type=STATE, required=True, help="Goal state X,Y,H.")
@radius_option
@words_option
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--plot", type=click.Path(dir_okay=False), help="Write a picture (.png, .svg, .pdf).")
def path(start, goal, radius, words, as_json, plot):
    """Shortest path from START to GOAL.

    Example: dubtour path --start 0,0,90 --goal 4,0,-90 --radius 1
    """
    check_output(plot, "--plot", PLOT_SUFFIXES)
    best = shortest_path(start, goal, radius, words)
    lengths = candidate_lengths(start, goal, radius, words)
    allowed = parse_words(words)
    cands = {
        w: (float(lengths[i]) if math.isfinite(lengths[i]) else None)
        for i, w in enumerate(WORDS) if w in allowed
    }
    if best is None:
        message = f"no path with words {','.join(allowed)} joins these states"
        if as_json:
            click.echo(json.dumps({"word": None, "length": None, "error": message,
                                   "candidates": cands}))
        else:
            click.echo(f"Error: {message}", err=True)
        sys.exit(1)
    if plot:
        from .plot import plot_path

        plot_path(best, goal, plot)
    if as_json:
        doc = best.to_dict()
        doc.update({"goal": list(goal), "candidates": cands})
        click.echo(json.dumps(doc, indent=2))
        return
    click.echo(f"{best.word}  length {best.length:.10g}  (radius {radius:g})")
    for seg in best.segments:
        click.echo(f"  {seg.type}  {seg.length:.10g}")
    click.echo("candidates: " + ", ".join(
        f"{w} {v:.6g}" if v is not None else f"{w} -" for w, v in cands.items()))
    if plot:
        click.echo(f"wrote {plot}")


def _echo_tour(result) -> None:
    click.echo(f"heading alpha* = {result.heading:.10g} rad ({result.heading_deg:.6g} deg), "
               f"{result.optimum}")
    click.echo(f"length {result.length:.10g} = legs {result.legs_length:.10g} + segment "
               f"{result.problem.segment_length:.10g}")
    click.echo(f"inbound  {result.inbound.word} {result.inbound.length:.10g}   "
               f"outbound {result.outbound.word} {result.outbound.length:.10g}")
    click.echo(f"{len(result.breakpoints)} breakpoints of L, {result.evaluations} evaluations "
               f"of L ({result.method})")


@main.command()
@click.option("--start", "-s", type=STATE, required=True, help="Start state X,Y,H.")
@click.option("--goal", "-g", type=STATE, required=True, help="Goal state X,Y,H.")
@click.option("--target", "-t", type=POINT, required=True, help="Target point X,Y.")
@radius_option
@click.option("--approach", "approach", type=float, default=0.0, show_default=True,
              help="la: straight distance flown toward the target before it.")
@click.option("--depart", "depart", type=float, default=0.0, show_default=True,
              help="lb: straight distance after the target (negative: leave before it).")
@words_option
@click.option("--method", type=click.Choice(METHODS), default="exact", show_default=True,
              help="exact: global optimum; paper: the paper's hybrid algorithm; grid: dense "
                   "sampling.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--plot", type=click.Path(dir_okay=False), help="Picture of the tour.")
@click.option("--plot-cost", type=click.Path(dir_okay=False),
              help="Picture of L(alpha) with breakpoints and the optimum.")
def tour(start, goal, target, radius, approach, depart, words, method, as_json, plot,
         plot_cost):
    """Optimal tour from START to GOAL through TARGET, choosing the heading alpha there.

    The vehicle flies straight with heading alpha from APPROACH before the target to DEPART
    after it (approach + depart >= 0).

    Example: dubtour tour --start 0,0,90 --goal 0,-1,-90 --target 0.5,-0.5 --radius 1
    --approach 1 --depart -0.5 --words ccc
    """
    check_output(plot, "--plot", PLOT_SUFFIXES)
    check_output(plot_cost, "--plot-cost", PLOT_SUFFIXES)
    result = solve_tour(start, goal, target, radius, approach=approach, depart=depart,
                        words=words, method=method)
    if plot or plot_cost:
        from .plot import plot_cost as draw_cost
        from .plot import plot_tour

        if plot:
            plot_tour(result, plot)
        if plot_cost:
            draw_cost(result, plot_cost)
    if as_json:
        click.echo(json.dumps(result.to_dict(), indent=2))
        return
    _echo_tour(result)
    for name in (plot, plot_cost):
        if name:
            click.echo(f"wrote {name}")


@main.command()
@click.option("--out", type=click.Path(file_okay=False), default="dubtour-demo",
              show_default=True, help="Folder for the figures (created if missing).")
@click.option("--no-plots", is_flag=True, help="Print the table only.")
def demo(out, no_plots):
    """Reproduce the paper's Section VI: table of printed vs computed optima, and figures."""
    from . import demo as paper

    data = paper.rows()
    click.echo("Wong, Kapila & Vaidyanathan (CDC 2004), Section VI: la = 1, lb = -0.5, r = 1\n")
    click.echo(paper.table(data))
    click.echo("\n" + paper.NOTE)
    if no_plots:
        return
    from .plot import plot_cost, plot_tour

    os.makedirs(out, exist_ok=True)
    written = []
    for r in data:
        stem = r["scenario"].replace("Fig. 1", "fig1").replace("(", "").replace(")", "")
        stem = f"{stem}-{r['words']}"
        res = r["result"]
        title = (f"{r['scenario']} ({r['words']}): alpha* = {res.heading:.4f}, "
                 f"L = {res.length:.4f} (legs {res.legs_length:.4f}), {res.optimum}")
        plot_tour(res, os.path.join(out, f"{stem}-tour.png"), title)
        plot_cost(res, os.path.join(out, f"{stem}-cost.png"), title)
        written += [f"{stem}-tour.png", f"{stem}-cost.png"]
    click.echo(f"\nwrote {len(written)} figures to {out}/: " + ", ".join(written))


if __name__ == "__main__":  # pragma: no cover
    main()
