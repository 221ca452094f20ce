"""Independent flight of a Dubins word for the tests: closed-form rotation about the turning
centres, written here and sharing no code with dubtour."""

from __future__ import annotations

import math

TAU = 2 * math.pi
SIGN = {"L": 1.0, "S": 0.0, "R": -1.0}


def fly(start, word: str, params, radius: float):
    """Fly ``word`` with normalised segment lengths ``params`` from ``start``."""
    x, y, h = (float(v) for v in start)
    for letter, s in zip(word, params, strict=True):
        k = SIGN[letter]
        if k == 0.0:
            x += radius * s * math.cos(h)
            y += radius * s * math.sin(h)
            continue
        # centre of the turning circle: one radius to the left (k = +1) or right (k = -1)
        cx = x - k * radius * math.sin(h)
        cy = y + k * radius * math.cos(h)
        h += k * s
        x = cx + k * radius * math.sin(h)
        y = cy - k * radius * math.cos(h)
    return (x, y, h)


def angle_gap(a: float, b: float) -> float:
    """|a - b| modulo 2 pi, in [0, pi]."""
    d = (a - b) % TAU
    return min(d, TAU - d)


def naive_words(q0, q1, radius: float) -> dict[str, float]:
    """Every word's length from ``q0`` to ``q1`` as textbook code computes it (Shkel &
    Lumelsky's closed forms, as in pydubins and much autopilot code): angles wrapped with a
    plain ``% (2 pi)``, no snapping of a rounding-sized arc, and strict existence tests
    (p^2 >= 0, |cos| <= 1). Absent words are left out."""
    dx, dy = q1[0] - q0[0], q1[1] - q0[1]
    d = math.hypot(dx, dy) / radius
    th = math.atan2(dy, dx)
    a, b = (q0[2] - th) % TAU, (q1[2] - th) % TAU
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    cab = math.cos(a - b)
    out = {}
    p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)
    if p2 >= 0:
        tmp = math.atan2(cb - ca, d + sa - sb)
        out["LSL"] = (-a + tmp) % TAU + math.sqrt(p2) + (b - tmp) % TAU
    p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)
    if p2 >= 0:
        tmp = math.atan2(ca - cb, d - sa + sb)
        out["RSR"] = (a - tmp) % TAU + math.sqrt(p2) + (-b + tmp) % TAU
    p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        out["LSR"] = (-a + tmp) % TAU + p + (-b + tmp) % TAU
    p2 = -2 + d * d + 2 * cab - 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        out["RSL"] = (a - tmp) % TAU + p + (b - tmp) % TAU
    c = (6 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8
    if abs(c) <= 1:
        p = (TAU - math.acos(c)) % TAU
        t = (a - math.atan2(ca - cb, d - sa + sb) + p / 2) % TAU
        out["RLR"] = t + p + (a - b - t + p) % TAU
    c = (6 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8
    if abs(c) <= 1:
        p = (TAU - math.acos(c)) % TAU
        t = (-a - math.atan2(ca - cb, d + sa - sb) + p / 2) % TAU
        out["LRL"] = t + p + (b - a - t + p) % TAU
    return {w: v * radius for w, v in out.items()}


def naive_tour_length(start, goal, target, radius, approach, depart, alpha, words) -> float:
    """L(alpha) from :func:`naive_words` over the allowed ``words`` (a collection of names)."""
    u = (math.cos(alpha), math.sin(alpha))
    a = (target[0] - approach * u[0], target[1] - approach * u[1], alpha)
    b = (target[0] + depart * u[0], target[1] + depart * u[1], alpha)
    legs = [min((v for w, v in naive_words(q0, q1, radius).items() if w in words),
                default=math.inf) for q0, q1 in ((start, a), (b, goal))]
    return legs[0] + legs[1] + approach + depart


#: Radii of the random problems: 1 half of the time.
RADII = (1.0, 1.0, 0.4, 2.5, 12.0)
#: The paper's three constraint cases: approach = depart = 0 (Fig. 1(e1)); both positive
#: (e2); approach > 0 > depart with approach + depart >= 0 (the look-ahead sensor, e3).
CASES = ("pass-through", "both-positive", "look-ahead")
SHORT = {"pass-through": "pass", "both-positive": "both", "look-ahead": "ahead"}


def random_tour(rng, case: str, words: str = "all", index: int = 0, radii=RADII,
                box: float = 3.0, heading_range=(-math.pi, 3 * math.pi)) -> dict:
    """One random single-target problem of constraint ``case`` (one of CASES), as a dict:
    start, goal, target, radius, approach, depart, words, case, id. The radius is drawn from
    ``radii``; start, goal and target lie in a box of +-``box`` radii, headings uniform in
    ``heading_range``; then approach and depart for the case (in that order of draws)."""
    import numpy as np

    r = float(rng.choice(radii))
    half = box * r
    start = np.array([*rng.uniform(-half, half, 2), rng.uniform(*heading_range)])
    goal = np.array([*rng.uniform(-half, half, 2), rng.uniform(*heading_range)])
    target = rng.uniform(-half, half, 2)
    if case == "pass-through":
        la = lb = 0.0
    elif case == "both-positive":
        la, lb = (float(v) for v in rng.uniform(0.05, 2.0, 2) * r)
    else:
        la = float(rng.uniform(0.05, 2.0) * r)
        lb = -float(rng.uniform(0.0, 1.0)) * la
    return dict(id=f"{index}-{case}-{words}-r{r:g}", start=start, goal=goal, target=target,
                radius=r, approach=la, depart=lb, words=words, case=case)


def random_tours(rng, n: int, words=("all",), **kw) -> list[dict]:
    """n problems of :func:`random_tour`, the cases in turn, each with every selection of
    ``words`` in turn (problem i: case i mod 3, words (i // 3) mod len(words))."""
    return [random_tour(rng, CASES[i % 3], words[(i // 3) % len(words)], i, **kw)
            for i in range(n)]


def constraint_states(target, approach, depart, alpha):
    """Entry and exit states (n, 3) of the constraint segment at headings ``alpha``, built
    here from the definition, not by dubtour: A = T - approach u, B = T + depart u."""
    import numpy as np

    alpha = np.atleast_1d(np.asarray(alpha, dtype=float))
    ux, uy = np.cos(alpha), np.sin(alpha)
    a = np.column_stack([target[0] - approach * ux, target[1] - approach * uy, alpha])
    b = np.column_stack([target[0] + depart * ux, target[1] + depart * uy, alpha])
    return a, b


def tour_length(start, goal, target, radius, approach, depart, alpha, words="all"):
    """L(alpha), (n,), from two calls of :func:`dubtour.shortest_length` (checked against
    OMPL elsewhere) on states built by :func:`constraint_states`; inf where no tour exists."""
    import numpy as np

    import dubtour

    a, b = constraint_states(target, approach, depart, alpha)
    return np.atleast_1d(dubtour.shortest_length(start, a, radius, words) + approach + depart
                         + dubtour.shortest_length(b, goal, radius, words))


def problem_length(p: dict, alpha):
    """:func:`tour_length` of a problem dict (as :func:`random_tour` makes)."""
    return tour_length(p["start"], p["goal"], p["target"], p["radius"], p["approach"],
                       p["depart"], alpha, p["words"])


#: Word subsets (LSL, RSR, LSR, RSL, RLR, LRL) drawn by :func:`random_tour_set`: all six, CSC,
#: CCC, and two mixed ones.
SUBSETS = ((1, 1, 1, 1, 1, 1), (1, 1, 1, 1, 0, 0), (0, 0, 0, 0, 1, 1), (1, 0, 1, 0, 0, 0),
           (0, 1, 0, 1, 0, 1))


def random_tour_set(n: int, seed: int, radius=1.0, allowed=(True,) * 6, subsets=None,
                    windows: bool = False):
    """n random problems as a :class:`dubtour.tour_exact.TourSet`, drawn as arrays.

    ``radius``: one radius, or a sequence to draw each problem's from. Approach in
    [0, 1.5) r, depart in [-0.5, 1.5) r but at least -approach; start, goal and target in a box
    of +-3 r, headings in [-pi, 3 pi). ``allowed``: the words of every problem, or
    ``subsets=p``: draw each problem's from :data:`SUBSETS` with probabilities ``p``.
    ``windows``: a third of the problems get a heading window (a random start, 0.05 to 6 rad).
    """
    import numpy as np

    from dubtour.tour_exact import TourSet

    rng = np.random.default_rng(seed)
    r = np.full(n, float(radius)) if np.isscalar(radius) else rng.choice(radius, n)
    box = 3.0 * r[:, None]
    la = rng.uniform(0, 1.5, n) * r
    lb = np.maximum(rng.uniform(-0.5, 1.5, n) * r, -la)
    start = np.column_stack([rng.uniform(-1, 1, (n, 2)) * box, rng.uniform(-np.pi, 3 * np.pi, n)])
    goal = np.column_stack([rng.uniform(-1, 1, (n, 2)) * box, rng.uniform(-np.pi, 3 * np.pi, n)])
    target = rng.uniform(-1, 1, (n, 2)) * box
    if subsets is not None:
        allowed = np.array(SUBSETS, bool)[rng.choice(len(SUBSETS), n, p=subsets)]
    lo = np.zeros(n)
    span = np.full(n, TAU)
    if windows:
        w = rng.random(n) < 1 / 3
        lo[w] = rng.uniform(0, TAU, w.sum())
        span[w] = rng.uniform(0.05, 6.0, w.sum())
    return TourSet.of(start, goal, target, r, la, lb, allowed, lo, span)
