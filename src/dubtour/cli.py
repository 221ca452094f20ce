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


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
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


if __name__ == "__main__":  # pragma: no cover
    main()
