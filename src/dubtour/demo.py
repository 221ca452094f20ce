"""The paper's Section VI, reproduced: the scenarios, what the paper printed, what we compute.

The printed results are attached to the wrong scenarios and leave out the constraint segment
(approach + depart = 0.5 km); see docs/paper.md. The table shows both our total and legs-only
lengths beside the printed numbers, so the reader can see this.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .tour import TourResult, solve_tour


@dataclass(frozen=True)
class Scenario:
    name: str
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    target: tuple[float, float]
    printed_heading: float
    printed_length: float
    printed_optimum: str


RADIUS = 1.0
APPROACH = 1.0
DEPART = -0.5

SCENARIOS = (
    Scenario("Fig. 1(e3)", (0.0, 0.0, 0.5 * np.pi), (0.0, -1.0, -0.5 * np.pi), (0.5, -0.5),
             0.9843, 11.46, "stationary"),
    Scenario("Fig. 1(d)", (0.0, 0.0, 1.5 * np.pi), (1.0, 0.0, 1.5 * np.pi), (-0.4, 0.0),
             0.3516, 11.96, "breakpoint"),
)


def solve(scenario: Scenario, words: str, method: str = "exact") -> TourResult:
    return solve_tour(scenario.start, scenario.goal, scenario.target, RADIUS,
                      approach=APPROACH, depart=DEPART, words=words, method=method)


def rows() -> list[dict]:
    """One row per scenario and word set, with the paper method's answer beside the exact one."""
    out = []
    for sc in SCENARIOS:
        for words in ("ccc", "all"):
            exact = solve(sc, words)
            paper = solve(sc, words, "paper")
            out.append({
                "scenario": sc.name, "words": words,
                "printed_heading": sc.printed_heading, "printed_length": sc.printed_length,
                "printed_optimum": sc.printed_optimum,
                "heading": exact.heading, "length": exact.length,
                "legs_length": exact.legs_length, "optimum": exact.optimum,
                "inbound": exact.inbound.word, "outbound": exact.outbound.word,
                "paper_heading": paper.heading, "paper_length": paper.length,
                "result": exact,
            })
    return out


def table(data: list[dict]) -> str:
    head = (f"{'scenario':11s} {'words':5s} | {'printed a*':>10s} {'printed L':>9s} "
            f"{'printed kind':>12s} | {'a*':>7s} {'L total':>8s} {'L legs':>8s} "
            f"{'kind':>10s} {'legs':>8s} | {'paper-method a*, L':>19s}")
    lines = [head, "-" * len(head)]
    for r in data:
        lines.append(
            f"{r['scenario']:11s} {r['words']:5s} | {r['printed_heading']:10.4f} "
            f"{r['printed_length']:9.2f} {r['printed_optimum']:>12s} | {r['heading']:7.4f} "
            f"{r['length']:8.4f} {r['legs_length']:8.4f} {r['optimum']:>10s} "
            f"{r['inbound'] + '+' + r['outbound']:>8s} | "
            f"{r['paper_heading']:8.4f}, {r['paper_length']:8.4f}"
        )
    return "\n".join(lines)


LEGEND = """\
Units: headings a* in radians (counter-clockwise from east, +x), lengths L in km (r = 1 km).
  L total = both legs + the constraint segment (la + lb = 0.5 km); L legs = the legs only.
  kind: stationary = dL/da = 0 inside a smooth piece of L (an ordinary minimum);
        breakpoint = the optimum is a one-sided limit at a discontinuity of L (an arc of a
        leg wrapping through 0, or a word appearing or disappearing); a* is then reported a
        margin of ~1e-6 rad inside it, so that other Dubins code flies the same length.
  legs = the words of the inbound and outbound legs (L left, R right, S straight).
  paper-method = the paper's own algorithm (simulated dynamics + bisection), for comparison."""

NOTE = """\
Printed values are the paper's Section VI (la = 1 km, lb = -0.5 km, r = 1 km). Our exact
CCC-only optimum of the scenario printed as "Fig. 1(d)" has the heading and the legs-only length
the paper prints for "Fig. 1(e3)", and vice versa: the printed results are attached to the
wrong scenarios, and the printed lengths leave out the 0.5 km constraint segment
(total = legs + la + lb). With all six words allowed the tours get shorter (or stay equal)."""
