"""The ``dubtour`` command line. It parses, calls the library and prints; it knows no geometry.

Headings on the command line are in degrees unless they end in ``rad``.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import sys

import click
import numpy as np

from . import __version__
from .atomic import atomic_files
from .dubins import candidate_lengths
from .errors import DubtourError, OutputError, install_hint
from .path import shortest_path
from .tour import METHODS, solve_tour
from .validate import MAX_HEADING, as_step, heading_bound_text, printable
from .words import WORDS, parse_words

PLOT_SUFFIXES = (".png", ".svg", ".pdf")


def parse_angle(text: str, field: str) -> float:
    """Degrees by default; a ``rad`` suffix means radians, a ``deg`` or ``°`` suffix degrees.

    Refused past :data:`~dubtour.validate.MAX_HEADING` rad (about 5.7 million degrees)."""
    t = text.strip().lower()
    try:
        if t.endswith("rad"):
            value = float(t[:-3])
        else:
            for suffix in ("deg", "°"):
                if t.endswith(suffix):
                    t = t[:-len(suffix)]
                    break
            value = math.radians(float(t))
    except ValueError:
        raise click.BadParameter(
            f"heading {text!r} is not a number (degrees, or radians with a 'rad' suffix)",
            param_hint=field,
        ) from None
    if not math.isfinite(value):
        raise click.BadParameter(f"heading {text!r} is not finite", param_hint=field)
    if abs(value) > MAX_HEADING:
        raise click.BadParameter(heading_bound_text(text, None), param_hint=field)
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
        raise click.BadParameter(exc.reason) from None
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


EXIT_STATUS = """Exit status: 0 solved (and every output written); 1 solved, but some rows carry an
error (batch only; the output is complete); 2 bad input, no feasible answer, or an output
that could not be written (nothing half-written is left)."""


def echo(text: str = "", err: bool = False) -> None:
    """Print ``text`` with its control characters escaped: names and paths from the input
    must not drive the terminal."""
    click.echo(printable(text), err=err)


class _Failure(click.ClickException):
    """The command was well formed but could not finish: exit status 2, no usage line."""

    exit_code = 2

    def __init__(self, message: str) -> None:
        super().__init__(printable(message))


class _Command(click.Command):
    """Turns the library's input errors into usage errors of this subcommand (its usage
    line, the message, exit status 2), and output errors into a one-line reason (exit 2)."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except DubtourError as exc:
            raise click.UsageError(printable(str(exc)), ctx) from None
        except OSError as exc:  # an output that cannot be written: the file is named
            if exc.errno == errno.EPIPE:
                raise  # stdout closed early (| head): click handles it quietly
            if isinstance(exc, OutputError) or exc.filename is None:
                raise _Failure(str(exc)) from None
            raise _Failure(f"{exc.filename}: {exc.strerror or exc}") from None


class _Group(click.Group):
    """Every subcommand reports errors as :class:`_Command` does, and no error message
    (click's own included: "No such option: ...") carries a raw control character."""

    command_class = _Command

    def make_context(self, info_name, args, parent=None, **extra):
        try:
            return super().make_context(info_name, args, parent, **extra)
        except click.ClickException as exc:
            exc.message = printable(exc.message)
            raise

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except click.ClickException as exc:
            exc.message = printable(exc.message)
            raise


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]},
             epilog=EXIT_STATUS)
@click.version_option(__version__, prog_name="dubtour")
def main() -> None:
    """Shortest Dubins paths and optimal target touring for fixed-wing UAVs.

    Positions are in any one length unit (the radius uses the same one). Headings are in
    degrees counter-clockwise from +x (east); append 'rad' for radians, e.g. 1.5708rad
    ('deg' or a degree sign for degrees is accepted too).
    """


@main.command(epilog=EXIT_STATUS)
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
            echo(json.dumps({"word": None, "length": None, "error": message,
                             "candidates": cands, **_states_doc(start=start, goal=goal)}))
        else:
            _echo_states(start=start, goal=goal)
            echo(f"Error: {message}", err=True)
        sys.exit(2)
    if plot:
        from .plot import plot_path

        with atomic_files([plot]) as tmp:
            plot_path(best, goal, tmp[plot])
    if as_json:
        doc = best.to_dict()
        doc.update({"goal": list(goal), "candidates": cands,
                    **_states_doc(start=start, goal=goal)})
        echo(json.dumps(doc, indent=2))
        return
    echo(f"{best.word}  length {best.length:.10g}  (radius {radius:g})")
    for seg in best.segments:
        echo(f"  {seg.type}  {seg.length:.10g}")
    echo("candidates: " + ", ".join(
        f"{w} {v:.6g}" if v is not None else f"{w} -" for w, v in cands.items()))
    _echo_states(start=start, goal=goal)
    if plot:
        echo(f"wrote {plot}")


def _echo_states(**states) -> None:
    """The states as understood: positions, headings in degrees and radians."""
    for label, q in states.items():
        echo(f"{label + ':':6s} ({q[0]:.10g}, {q[1]:.10g}), heading {math.degrees(q[2]):.10g} "
             f"deg = {q[2]:.10g} rad")


def _states_doc(**states) -> dict:
    return {"understood": {label: {"x": q[0], "y": q[1], "heading_rad": q[2],
                                   "heading_deg": math.degrees(q[2])}
                           for label, q in states.items()}}


def _echo_tour(result) -> None:
    echo(f"heading alpha* = {result.heading:.10g} rad ({result.heading_deg:.6g} deg), "
         f"{result.optimum}")
    echo(f"length {result.length:.10g} = legs {result.legs_length:.10g} + segment "
         f"{result.problem.segment_length:.10g}")
    if result.margin:
        echo(f"infimum at {result.infimum_heading:.10g} rad, length "
             f"{result.infimum_length:.10g} (on the breakpoint; alpha* is a margin of "
             f"{result.margin:.2g} rad inside it, costing {result.margin_cost:.2g})")
    echo(f"inbound  {result.inbound.word} {result.inbound.length:.10g}   "
         f"outbound {result.outbound.word} {result.outbound.length:.10g}")
    echo(f"{len(result.breakpoints)} breakpoints of L, {result.evaluations} evaluations "
         f"of L ({result.method})")


@main.command(epilog=EXIT_STATUS)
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
    after it (approach + depart >= 0). Where the optimum is a breakpoint of L (an arc
    vanishing, a word appearing), alpha* is reported a small margin inside it, so that other
    Dubins code flies the same length; the exact infimum, the margin and its cost are printed
    too (JSON: infimum_heading, infimum_length, margin, margin_cost).

    Example: dubtour tour --start 0,0,90 --goal 0,-1,-90 --target 0.5,-0.5 --radius 1
    --approach 1 --depart -0.5 --words ccc
    """
    check_output(plot, "--plot", PLOT_SUFFIXES)
    check_output(plot_cost, "--plot-cost", PLOT_SUFFIXES)
    if plot and plot_cost and os.path.abspath(plot) == os.path.abspath(plot_cost):
        raise click.BadParameter(f"{plot!r} is also the --plot file", param_hint="--plot-cost")
    result = solve_tour(start, goal, target, radius, approach=approach, depart=depart,
                        words=words, method=method)
    pictures = [name for name in (plot, plot_cost) if name]
    if pictures:
        from .plot import plot_cost as draw_cost
        from .plot import plot_tour

        with atomic_files(pictures) as tmp:
            if plot:
                plot_tour(result, tmp[plot])
            if plot_cost:
                draw_cost(result, tmp[plot_cost])
    if as_json:
        echo(json.dumps({**result.to_dict(), **_states_doc(start=start, goal=goal)},
                        indent=2))
        return
    _echo_tour(result)
    _echo_states(start=start, goal=goal)
    for name in pictures:
        echo(f"wrote {name}")


@main.command(epilog=EXIT_STATUS)
@click.option("--out", type=click.Path(file_okay=False), default="dubtour-demo",
              show_default=True, help="Folder for the figures (created if missing).")
@click.option("--no-plots", is_flag=True, help="Print the table only.")
def demo(out, no_plots):
    """Reproduce the paper's Section VI: table of printed vs computed optima, and figures."""
    from . import demo as paper

    data = paper.rows()
    click.echo("Wong, Kapila & Vaidyanathan (CDC 2004), Section VI: la = 1 km, lb = -0.5 km, "
               "r = 1 km\n")
    click.echo(paper.table(data))
    click.echo("\n" + paper.LEGEND + "\n\n" + paper.NOTE)
    if no_plots:
        return
    from .plot import plot_cost, plot_tour

    if os.path.exists(out) and not os.path.isdir(out):
        raise click.BadParameter(f"{out!r} exists and is not a folder", param_hint="--out")
    figures = []
    for r in data:
        stem = r["scenario"].replace("Fig. 1", "fig1").replace("(", "").replace(")", "")
        stem = f"{stem}-{r['words']}"
        res = r["result"]
        title = (f"{r['scenario']} ({r['words']}): alpha* = {res.heading:.4f}, "
                 f"L = {res.length:.4f} (legs {res.legs_length:.4f}), {res.optimum}")
        figures += [(plot_tour, res, f"{stem}-tour.png", title),
                    (plot_cost, res, f"{stem}-cost.png", title)]
    created = _make_folder(out)
    try:  # all the figures or none
        with atomic_files([os.path.join(out, name) for _, _, name, _ in figures]) as tmp:
            for draw, res, name, title in figures:
                draw(res, tmp[os.path.join(out, name)], title, unit="km")
    except BaseException:
        _remove_folders(created)
        raise
    echo(f"\nwrote {len(figures)} figures to {out}/: " + ", ".join(f[2] for f in figures))


# ------------------------------------------------------------------------------------ plan

PLAN_FORMATS = ("plan", "wpl", "kml", "geojson", "csv", "json")


def _formats(ctx, param, value):
    if value is None:
        return None
    names = [v.strip().lower() for v in value.split(",") if v.strip()]
    if not names:
        raise click.BadParameter(f"expected a comma list of {', '.join(PLAN_FORMATS)}, "
                                 f"got {value!r}")
    for name in names:
        if name not in PLAN_FORMATS:
            raise click.BadParameter(f"unknown format {name!r}; choose from "
                                     f"{', '.join(PLAN_FORMATS)}")
    return tuple(dict.fromkeys(names))


def _write_all(texts: dict[str, str], plot: str | None, draw) -> None:
    """Write every file, or none: all go to temporary files first, renamed only at the end."""
    names = list(texts) + ([plot] if plot else [])
    with atomic_files(names) as tmp:
        for filename, text in texts.items():
            try:
                with open(tmp[filename], "w", encoding="utf-8", newline="") as f:
                    f.write(text)
                    f.flush()
                    os.fsync(f.fileno())
            except OSError as exc:
                raise OutputError(f"{filename}: cannot write: {exc.strerror or exc}") from None
        if plot:
            try:
                draw(tmp[plot])
            except OSError as exc:
                raise OutputError(f"{plot}: cannot write: {exc.strerror or exc}") from None


#: Missions with this many targets or more say what they are doing while they solve (in the
#: given order; when the order is chosen, from :data:`PROGRESS_ORDER_TARGETS`).
PROGRESS_TARGETS = 1000
PROGRESS_ORDER_TARGETS = 50


def _progress(targets: int, order: str = "given"):
    """A progress reporter (lines on stderr, with the time so far) for a long mission."""
    if targets < (PROGRESS_ORDER_TARGETS if order == "optimize" else PROGRESS_TARGETS):
        return None
    import time

    t0 = time.monotonic()
    echo(f"plan: {targets} targets; this takes a while", err=True)

    def say(text: str) -> None:
        echo(f"plan: {time.monotonic() - t0:7.1f} s  {text}", err=True)

    return say


def _check_outputs(names: dict[str, str], mission: str) -> None:
    """Refuse, before any work, an output ({option: file}) that is a folder or the mission
    file itself."""
    for option, name in names.items():
        if os.path.isdir(name):
            raise click.BadParameter(f"{name!r} is a folder; an output file cannot replace it "
                                     f"(remove it, or choose another --out)", param_hint=option)
        if os.path.exists(name) and os.path.samefile(name, mission):
            raise click.BadParameter(f"{name!r} is the mission file itself; writing it would "
                                     f"overwrite the input (choose another --out)",
                                     param_hint=option)


def _make_folder(folder: str) -> list[str]:
    """Create ``folder`` and its missing parents; return those created, deepest first."""
    created = []
    p = os.path.abspath(folder)
    while not os.path.lexists(p):
        created.append(p)
        parent = os.path.dirname(p)
        if parent == p:
            break
        p = parent
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as exc:
        _remove_folders(created)
        raise OutputError(f"{folder}: cannot create the folder: {exc.strerror or exc}") from None
    return created


def _remove_folders(created: list[str]) -> None:
    for folder in created:
        with contextlib.suppress(OSError):
            os.rmdir(folder)


def _echo_plan(spec, result, rows, echo) -> None:
    v = spec.vehicle
    n = len(spec.targets)
    source = "" if v.radius_from == "radius" else f" (from speed and {v.radius_from})"
    echo(f"{spec.path}: {n} target{'s' if n != 1 else ''}, radius {v.radius:.6g} m{source}, "
         f"words {spec.words}")
    segments = result.length - result.legs_length
    echo(f"length {result.length:.3f} m = legs {result.legs_length:.3f} m + constraint "
         f"segments {segments:.3f} m")
    if v.speed is not None:
        echo(f"time {result.length / v.speed:.1f} s at {v.speed:.6g} m/s")
    for label, q in (("start", spec.start), ("goal", spec.goal)):
        course = float(spec.course_deg(q[0], q[1], q[2]))
        echo(f"{label:5s} ({q[0]:.1f}, {q[1]:.1f}) m, heading {math.degrees(q[2]):.2f} deg, "
             f"course {course:.2f} deg")
    echo(f"  {'target':12s} {'x m':>10s} {'y m':>10s} {'heading':>8s} {'course':>7s}  "
         f"{'constraint':24s} {'leg in':>14s} {'entry at':>11s}")
    for row in rows:
        when = "" if row["t_entry_s"] is None else f" {row['t_entry_s']:8.1f} s"
        echo(f"  {row['name'][:12]:12s} {row['x_m']:10.1f} {row['y_m']:10.1f} "
             f"{row['heading_deg']:8.2f} {row['course_deg']:7.2f}  {row['constraint']:24s} "
             f"{row['leg_word']} {row['leg_m']:8.1f} m {row['s_entry_m']:9.1f} m{when}")
    last = result.legs[-1]
    echo(f"  {'goal':12s} {'':10s} {'':10s} {'':8s} {'':7s}  {'':24s} "
         f"{last.word} {last.length:8.1f} m")
    echo("  (heading: degrees counter-clockwise from east; course: compass degrees, "
         f"clockwise from {'true' if spec.origin is not None else 'grid'} north)")


@main.command(epilog=EXIT_STATUS)
@click.argument("mission", type=click.Path(exists=True, dir_okay=False))
@click.option("--out", type=click.Path(file_okay=False), default=".", show_default=True,
              help="Folder for the outputs (created if missing).")
@click.option("--format", "formats", callback=_formats, metavar="LIST",
              help="Comma list of plan, wpl, kml, geojson, csv, json. Default: every format "
                   "the mission has what it needs for.")
@click.option("--spacing", default="25 m", show_default=True,
              help="Waypoint spacing along the path, with its unit (e.g. 25m, 0.1km).")
@click.option("--plot", type=click.Path(dir_okay=False),
              help="Picture of the mission (.png, .svg, .pdf).")
@click.option("--json", "as_json", is_flag=True,
              help="Print the JSON result (as in the .json output) instead of the summary.")
def plan(mission, out, formats, spacing, plot, as_json):
    """Plan the mission in MISSION (a TOML file) and write it for autopilots and maps.

    Outputs are named after the mission file: mission.plan (QGroundControl), mission.waypoints
    (QGC WPL 110), mission.kml, mission.geojson, mission.csv (timed waypoints) and
    mission.json (dubtour's result). The schema is in docs/mission-file.md.

    Example: dubtour plan examples/geographic.toml --out flight --plot flight/mission.png
    """
    from .export import render
    from .mission_file import (
        COMBINED_FORMATS,
        OUTPUT_SUFFIXES,
        TeamSpec,
        load_mission,
        summary_rows,
        team_geojson,
        team_kml,
    )
    from .units import parse_length

    if plot and os.path.dirname(os.path.abspath(plot)) == os.path.abspath(out):
        check_output(os.path.basename(plot), "--plot", PLOT_SUFFIXES)  # --out is made below
    else:
        check_output(plot, "--plot", PLOT_SUFFIXES)
    try:
        step = parse_length(spacing, "--spacing", positive=True)
    except DubtourError as exc:
        raise click.BadParameter(exc.reason,
                                 param_hint="--spacing") from None
    if not out:
        raise click.BadParameter("an empty name; use --out . for the current folder",
                                 param_hint="--out")
    if os.path.exists(out) and not os.path.isdir(out):
        raise click.BadParameter(f"{out!r} exists and is not a folder", param_hint="--out")
    spec = load_mission(mission)
    for warning in spec.warnings:
        echo(f"warning: {warning}", err=True)
    skipped = []
    if formats is None:
        chosen = spec.available_formats()
        skipped = [f for f in PLAN_FORMATS if f not in chosen]
    else:
        reasons = spec.missing_for(formats)
        if reasons:
            raise click.UsageError("; ".join(reasons), click.get_current_context())
        chosen = formats
    if isinstance(spec, TeamSpec):
        team = spec.solve()
        units = [(spec.mission_for(i, route), route, v.name)
                 for i, (route, v) in enumerate(zip(team.routes, spec.vehicles, strict=True))]
    else:
        planned = {f: os.path.join(out, spec.name + OUTPUT_SUFFIXES[f]) for f in chosen}
        _check_outputs({**{f"--out ({f})": p for f, p in planned.items()},
                        **({"--plot": plot} if plot else {})}, mission)
        team = None
        units = [(spec, spec.solve(progress=_progress(len(spec.targets), spec.order)), "")]
    texts = {}
    reports = []
    combined: dict[str, list[tuple[str, str]]] = {}
    for sub, result, vehicle_name in units:
        try:
            as_step(step, float(np.sum(result.piece_lengths())), "--spacing")
        except DubtourError as exc:
            raise click.BadParameter(exc.reason, param_hint="--spacing") from None
        rows = summary_rows(sub, result)
        paths = {f: os.path.join(out, sub.name + OUTPUT_SUFFIXES[f]) for f in chosen
                 if team is None or f not in COMBINED_FORMATS}
        track = sub.track(result, step) if any(f != "json" for f in chosen) else None
        doc = result.to_dict(speed=sub.vehicle.speed)
        doc["courses_deg"] = [row["course_deg"] for row in rows]
        doc["per_target"] = rows
        doc["mission"] = sub.to_dict()
        doc["outputs"] = {f: os.path.basename(p) for f, p in paths.items()}
        if track is not None:
            doc["waypoints"] = {"spacing_m": step, "count": len(track)}
        for f in chosen:
            if f == "json":
                continue
            text = render(sub.track_for(track, f), f)
            if f in paths:
                texts[paths[f]] = text
            else:  # one file for the whole team
                combined.setdefault(f, []).append((vehicle_name, text))
        if "json" in chosen:
            texts[paths["json"]] = json.dumps(doc, indent=2, allow_nan=False) + "\n"
        reports.append((sub, result, rows, track, paths, doc))
    joiners = {"kml": team_kml, "geojson": team_geojson}
    for f, parts in combined.items():
        texts[os.path.join(out, spec.name + OUTPUT_SUFFIXES[f])] = joiners[f](parts)
    if team is not None and "json" in chosen:
        summary = os.path.join(out, spec.name + OUTPUT_SUFFIXES["json"])
        texts[summary] = json.dumps(team.to_dict(), indent=2, allow_nan=False) + "\n"
    if team is not None:  # the names are known once the routes are
        _check_outputs({**{f"--out ({os.path.basename(t)})": t for t in texts},
                        **({"--plot": plot} if plot else {})}, mission)
    created = _make_folder(out) if texts or plot else []

    def draw(filename):
        from .plot import plot_mission
        from .team import plot_team

        if team is None:
            plot_mission(units[0][1], filename, unit="m")  # the file's local frame
        else:
            plot_team(team, filename, unit="m")

    try:
        _write_all(texts, plot, draw)
    except BaseException:
        _remove_folders(created)
        raise
    if as_json:
        docs = [r[-1] for r in reports]
        echo(json.dumps(docs[0] if team is None else {"team": team.to_dict(), "missions": docs},
                        indent=2, allow_nan=False))
    say = (lambda text: echo(text, err=True)) if as_json else echo
    if team is not None:
        say(f"{spec.path}: {len(spec.targets)} targets over {len(team.routes)} vehicles, "
            f"objective {team.objective}: total {team.length:.3f} m, makespan "
            f"{team.makespan:.1f}"
            + (" s" if all(v.speed for v in team.vehicles) else
               " (a vehicle without a speed counts 1 m/s)"))
    for sub, result, rows, track, paths, _ in reports:
        if not as_json:
            _echo_plan(sub, result, rows, say)
        if track is not None:
            say(f"{len(track)} waypoints every {step:g} m")
        if paths:
            say(f"wrote {', '.join(os.path.basename(p) for p in paths.values())} to {out}")
    if combined:
        say(f"wrote {', '.join(spec.name + OUTPUT_SUFFIXES[f] for f in combined)} (every "
            f"vehicle) to {out}")
    if plot:
        say(f"wrote {plot}")
    if skipped:
        say("not written (the mission lacks what they need): " + ", ".join(
            f"{f} ({', '.join(spec.missing_keys(f))})" for f in skipped))


@main.command(epilog=EXIT_STATUS)
@click.argument("mission", required=False, type=click.Path(exists=True, dir_okay=False))
@click.option("--port", "-p", type=click.IntRange(0, 65535), default=8000, show_default=True,
              help="TCP port to listen on (0: any free one; the address is printed).")
@click.option("--host", default="127.0.0.1", show_default=True,
              help="Address to listen on. Anything but a loopback address lets other machines "
                   "use the page, which has no password.")
def serve(mission, port, host):
    """The planner page: plan tours and missions by hand in a browser, export the flight.

    Serves a local web page until Ctrl-C and prints its address; MISSION (a mission file,
    read once at the start) opens in the page. Nothing is written to disk: exports are
    downloads. Needs the serve extra: pip install 'dubtour[serve]'. See docs/serve.md.

    Example: dubtour serve examples/multi-target.toml
    """
    try:
        from .serve import run
    except ImportError as exc:  # pragma: no cover - the extra is not installed
        raise click.UsageError(f"dubtour serve needs starlette and uvicorn: pip install "
                               f"'dubtour[serve]' ({exc})") from None
    run(mission, host, port, echo)


class _JobError(click.ClickException):
    """The batch job could not run (no usage line: the command was well formed)."""

    exit_code = 2


@main.command()
@click.argument("input_path", metavar="INPUT", type=click.Path(dir_okay=False))
@click.option("--out", "-o", "output", required=True, type=click.Path(dir_okay=False),
              help="Output file, .parquet or .csv (refused if it exists, unless --resume).")
@click.option("--resume", is_flag=True,
              help="Finish an interrupted run from OUTPUT.parts/ (no row lost or repeated).")
@click.option("--workers", "-j", type=click.IntRange(min=1),
              help="Solver threads in this process  [default: every core]")
@click.option("--chunk-size", type=click.IntRange(min=1),
              help="Rows solved and written together  [default: 8192; an eighth of the "
                   "input, not under 2048, below 65,536 rows]")
@click.option("--scheduler", metavar="ADDRESS",
              help="Run the chunks on an existing Dask cluster, e.g. tcp://host:8786.")
@click.option("--grid", type=click.IntRange(min=8),
              help="Bracketing cells of the exact solver  [default: 128]")
def batch(input_path, output, resume, workers, chunk_size, scheduler, grid):
    """Solve one touring problem a row of INPUT (CSV, JSON Lines or Parquet) into OUTPUT.

    Columns: start_x, start_y, start_heading, goal_x, goal_y, goal_heading, target_x,
    target_y, radius, approach, depart, and optionally words (default all). Headings are in
    radians; start_heading_deg / goal_heading_deg mean degrees. OUTPUT holds every input
    column plus heading, length, legs_length, inbound_word, outbound_word, optimum,
    infimum_heading, infimum_length (see `tour`: a breakpoint optimum is reported a margin
    inside it) and error.

    Exit status: 0 every row solved, 1 some rows carry an error (the output is complete),
    2 the job did not complete (one line says why).

    Example: dubtour batch problems.csv --out tours.parquet
    """
    try:
        from . import batch as engine
    except ImportError as exc:
        raise click.UsageError(f"dubtour batch needs the batch extra ({exc}): "
                               f"{install_hint('batch')}") from None
    try:
        summary = engine.run(input_path, output, resume=resume, workers=workers,
                             chunk_size=chunk_size, scheduler=scheduler, grid=grid)
    except engine.BatchError as exc:
        raise _JobError(str(exc)) from None
    except KeyboardInterrupt:
        click.echo(f"\ninterrupted: the rows done are kept in {output}.parts/; run the same "
                   "command with --resume to finish", err=True)
        sys.exit(130)
    rate = (summary.rows - summary.resumed_rows) / max(summary.seconds, 1e-9)
    click.echo(f"wrote {summary.output}: {summary.rows:,} rows, {summary.errors:,} with an "
               f"error ({summary.seconds:.1f} s, {rate:,.0f} rows/s)")
    for line in summary.examples:
        click.echo(f"  {line}")
    if summary.errors > len(summary.examples):
        click.echo(f"  ... see the error column of {summary.output}")
    sys.exit(summary.exit_status)


if __name__ == "__main__":  # pragma: no cover
    main()
