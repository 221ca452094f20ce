"""method="paper" against method="exact", and the breakpoints both rely on.

On 60 random problems (the three constraint cases, CCC-only and all words; those without any tour
are skipped):

- The paper's hybrid algorithm (simulated dynamics on each smooth piece of L, bisection where a
  piece has no stationary point, best piece wins) is never better than the exact global optimum,
  and agrees with it on most problems. Where it does not, the test checks the reason: the exact
  optimum's smooth piece is not unimodal (L has two or more local minima on it, counting the
  piece's ends), and one descent per piece ends in the other one. That is a limitation of the
  method as the paper describes it, not of this implementation.
- Every reported breakpoint's one-sided limits are those of L, evaluated independently just
  beside it; its kind is what it claims (the word appears, disappears, wraps an arc, or takes over
  as the leg's best); and L has no jump on a dense grid except at a reported breakpoint, and no
  change of best word except at a reported breakpoint of that leg.

L is evaluated here with :func:`dubtour.shortest_length` / :func:`dubtour.segment_table` on
constraint states built by the test, never through the solver's own TourProblem.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from oracle import CASES, SHORT, constraint_states, problem_length, random_tour

import dubtour
from dubtour import WORDS
from dubtour.tour import solve_tour

TWO_PI = 2.0 * np.pi
H = 1e-8  # offset of the one-sided evaluations beside a breakpoint
CLUSTER = 10 * H  # breakpoints closer than this are looked at as one


N = 60  # problems with a tour (made when first asked for, not at import)


@functools.cache
def _problems(n=N):
    rng = np.random.default_rng(5)
    out = []
    while len(out) < n:
        i = len(out)
        case = CASES[i % 3]
        words = "ccc" if (i // 3) % 2 == 0 else "all"
        p = random_tour(rng, case, words, i, heading_range=(0.0, TWO_PI))
        p["id"] = f"{i}-{SHORT[case]}-{words}-r{p['radius']:g}"
        try:
            p["exact"] = _solve(p)
        except dubtour.DubtourError:
            continue  # CCC-only without any tour: see test_tour_random.py
        out.append(p)
    return out


def _solve(p, method="exact"):
    return solve_tour(p["start"], p["goal"], p["target"], p["radius"], approach=p["approach"],
                      depart=p["depart"], words=p["words"], method=method)


def _states(p, alpha):
    return constraint_states(p["target"], p["approach"], p["depart"], alpha)


tour_length = problem_length


def leg_tables(p, alpha):
    """Normalised (t, p, q) of every word of each leg, (n, 6, 3) each, NaN where absent."""
    a, b = _states(p, alpha)
    r, w = p["radius"], p["words"]
    return (dubtour.segment_table(p["start"], a, r, w), dubtour.segment_table(b, p["goal"], r, w))


def leg_lengths(p, alpha):
    out = []
    for table in leg_tables(p, alpha):
        total = table.sum(axis=-1) * p["radius"]
        out.append(np.where(np.isnan(total), np.inf, total))
    return out


def gap(a, b):
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - b))))




@pytest.fixture(scope="module")
def paper_results():
    return [_solve(p, "paper") for p in _problems()]


def _optimum_piece(p, res):
    """The smooth piece of L (between consecutive breakpoints) on which res's optimum lies.

    At a breakpoint optimum the piece is the side with the smaller one-sided value.
    """
    edges = np.unique([b.alpha for b in res.breakpoints])
    if edges.size == 0:
        return res.heading, res.heading + TWO_PI
    a = res.infimum_heading
    if res.optimum == "breakpoint":
        lm, lp = tour_length(p, [a - H, a + H])
        a = a - H if lm <= lp else a + H
    a %= TWO_PI
    i = np.searchsorted(edges, a)
    lo = edges[i - 1] if i > 0 else edges[-1] - TWO_PI
    hi = edges[i] if i < edges.size else edges[0] + TWO_PI
    return lo, hi


def _local_minima(p, lo, hi, n=4001):
    """Local minima of L on (lo, hi), the piece's ends included (an end whose neighbour is
    higher counts), from a dense sample a hair inside the ends."""
    x = np.linspace(lo + H, hi - H, n)
    y = tour_length(p, x)
    y = np.where(np.isfinite(y), y, np.nanmax(np.where(np.isfinite(y), y, np.nan)) + 1.0)
    pad = np.concatenate([[np.inf], y, [np.inf]])
    is_min = (pad[1:-1] < pad[:-2]) & (pad[1:-1] <= pad[2:])
    return x[is_min], y[is_min]


def _beats(paper, exact, radius):
    """The paper's optimum is shorter than the exact one by more than 1e-9 per unit of radius
    (the infima: each method's reported heading is moved off a breakpoint by its own margin)."""
    return paper.infimum_length < exact.infimum_length - 1e-9 * max(1.0, radius)


@pytest.mark.slow
def test_paper_method_against_exact(paper_results):
    agree, findings = 0, []
    for p, paper in zip(_problems(), paper_results, strict=True):
        exact = p["exact"]
        assert paper.method == "paper"
        assert paper.optimum in ("stationary", "breakpoint")
        assert abs(paper.length - tour_length(p, paper.heading)[0]) <= 1e-9, p["id"]
        if (abs(paper.infimum_length - exact.infimum_length) <= 1e-7
                or gap(paper.infimum_heading, exact.infimum_heading) <= 1e-6):
            agree += 1  # the same optimum (same heading; lengths: test_paper_never_beats_exact)
            continue
        if _beats(paper, exact, p["radius"]):
            continue  # a bug of the exact solver: test_paper_never_beats_exact
        # Why not: the exact optimum's piece has several local minima and the paper's single
        # descent on that piece settled in another one (or at the other end).
        lo, hi = _optimum_piece(p, exact)
        xs, ys = _local_minima(p, lo, hi)
        findings.append((p["id"], paper.length - exact.length, xs.size))
        assert xs.size >= 2, (
            f"{p['id']}: paper {paper.length!r} at {paper.heading!r} vs exact {exact.length!r} at "
            f"{exact.heading!r} ({exact.optimum}), but L is unimodal on the exact optimum's piece "
            f"[{lo!r}, {hi!r}]: the paper's descent should have found it"
        )
        assert ys.min() >= exact.infimum_length - 1e-9
    rate = agree / N
    # Measured (seed 5): the same optimum on 57 of 60 problems (95 %); lengths within 1e-7 on
    # only 43, because on 21 CCC-only problems the optimum is a word's appearance or
    # disappearance and the exact solver stops short of it (test_paper_never_beats_exact).
    # The 3 disagreements are pieces with two local minima, where one descent per piece, started
    # at the piece's midpoint, goes to the worse one:
    #   - 18-pass-ccc-r12 (+5.83) and 43-both-ccc-r2.5 (+0.038): the optimum is a one-sided
    #     limit at one end of the piece (RLR disappears / LRL appears there, and L drops to it
    #     like a square root); the descent rolls to the other end (a wrap), whose one-sided
    #     value is higher; an interior hump separates them and is never crossed;
    #   - 34-both-all-r2.5 (+0.0011): two interior minima (39.504 near -0.614, 39.3815 at
    #     0.6518); the paper ends at the piece's right end (39.3826), 0.005 from the better one.
    # The threshold (51 of 60) leaves room for a changed seed or solver without hiding a
    # collapse of the method.
    assert rate >= 0.85, (rate, findings)


@pytest.mark.slow
def test_paper_never_beats_exact(paper_results):
    beaten = [(p["id"], paper.infimum_length - p["exact"].infimum_length)
              for p, paper in zip(_problems(), paper_results, strict=True)
              if _beats(paper, p["exact"], p["radius"])]
    assert not beaten


#: Reproducer of the bug above (found with seed 2002, written out): the optimum is the right
#: side of the appearance of outbound RLR at alpha ~ 0.55704877484.
APPEAR = dict(start=(-0.8823653343401605, -0.9814497654555617, 1.2036285762468617),
              goal=(0.8102566463394365, 1.0951758262866518, 0.8571804213620012),
              target=np.array([0.9641115714962858, -0.6060316548365037]), radius=0.4,
              approach=0.615409024907678, depart=0.4646730723518777, words="ccc")


def _closure_error(res):
    a, b = (np.ravel(x) for x in res.segment)
    ends = [(res.inbound.start, res.problem.start), (res.inbound.end, a),
            (res.outbound.start, b), (res.outbound.end, res.problem.goal)]
    return max(max(abs(np.cos(g[2]) - np.cos(w[2])), abs(np.sin(g[2]) - np.sin(w[2])),
                   float(np.hypot(g[0] - w[0], g[1] - w[1]))) for g, w in ends)


def test_appear_reproducer_paper_tour_is_genuine():
    """The paper's shorter tour on APPEAR is a real one: it closes and its length is L."""
    paper = _solve(APPEAR, "paper")
    assert _closure_error(paper) <= 1e-9 * max(1.0, APPEAR["radius"])
    assert abs(paper.length - tour_length(APPEAR, paper.heading)[0]) <= 1e-12
    outbound = [b for b in paper.breakpoints if b.kind == "appear" and b.leg == "outbound"
                and abs(b.alpha - paper.infimum_heading) < 1e-9]
    assert outbound and outbound[0].word == "RLR"


def test_appear_reproducer_exact_is_the_infimum():
    exact = _solve(APPEAR)
    paper = _solve(APPEAR, "paper")
    near = exact.infimum_heading + np.concatenate([-np.logspace(-9, -15, 25),
                                                   np.logspace(-15, -9, 25)])
    assert exact.infimum_length <= float(np.min(tour_length(APPEAR, near))) + 1e-9
    assert exact.infimum_length <= paper.infimum_length + 1e-9


def _clusters(bps):
    """Breakpoints sorted by heading, grouped when closer than CLUSTER (cyclically)."""
    bps = sorted(bps, key=lambda b: b.alpha)
    groups: list[list] = []
    for b in bps:
        if groups and b.alpha - groups[-1][-1].alpha < CLUSTER:
            groups[-1].append(b)
        else:
            groups.append([b])
    if len(groups) > 1 and groups[0][0].alpha + TWO_PI - groups[-1][-1].alpha < CLUSTER:
        groups[0] = groups.pop() + groups[0]
    return groups


def _same_limit(got, want, tol):
    if np.isinf(got) or np.isinf(want):
        return got == want
    return abs(got - want) <= tol


# Tolerances on |L(alpha -+ H) - limit| in units of max(1, r). Beside a wrap or a word change L
# is Lipschitz, so the offset costs about slope * H ~ 1e-7. Beside a word's appearance its length
# grows like a square root of the distance, so the offset costs up to c sqrt(H) (measured up to
# 3.7e-4 at H = 1e-8).
LIMIT_TOL = {"wrap": 1e-5, "word-change": 1e-5, "appear": 2e-3, "disappear": 2e-3}


@pytest.mark.parametrize("k", range(N))
def test_breakpoint_limits_are_those_of_L(k):
    p = _problems()[k]
    res = p["exact"]
    scale = max(1.0, p["radius"])
    assert res.breakpoints, "L on a full turn of headings always has breakpoints here"
    for b in res.breakpoints:
        assert 0.0 <= b.alpha < TWO_PI
        assert b.leg in ("inbound", "outbound")
        assert b.kind in LIMIT_TOL
        assert b.word in dubtour.parse_words(p["words"])
        if b.kind == "word-change":
            assert b.left == pytest.approx(b.right, abs=1e-9)
    for group in _clusters(res.breakpoints):
        # Events closer than CLUSTER (often the same heading: LRL's first arc and RLR's last
        # arc wrap together where both spell the path RL) are looked at from outside the group:
        # L just below it is the left limit of one of them, L just above the right limit of one.
        first, last = group[0], group[-1]
        left, right = tour_length(p, [first.alpha - H, last.alpha + H])
        assert any(_same_limit(left, b.left, LIMIT_TOL[b.kind] * scale) for b in group), (
            f"L(alpha - {H}) = {left!r} left of {group}")
        assert any(_same_limit(right, b.right, LIMIT_TOL[b.kind] * scale) for b in group), (
            f"L(alpha + {H}) = {right!r} right of {group}")
        if len(group) == 1 and first.kind == "word-change":
            assert _same_limit(right, left, 1e-5 * scale)  # continuous across a word change


#: Reproducer (found with seed 2002, written out): inbound RLR (last arc) and LRL (first arc)
#: wrap at the same heading alpha0 ~ 3.83994947770; L jumps there from 46.338 to 62.046.
TWIN = dict(start=(1.4966962290932013, -2.4875849390233107, 4.989428217813926),
            goal=(-2.2434724469640512, -2.691427631770061, 1.1157831126925848),
            target=np.array([-1.2887856492664866, 0.7729546165977741]), radius=2.5,
            approach=2.696634159800333, depart=3.1017462980595143, words="ccc")


def test_twin_wrap_reproducer_limits_are_consistent():
    res = _solve(TWIN)
    scale = max(1.0, TWIN["radius"])
    bps = sorted(res.breakpoints, key=lambda b: b.alpha)
    twins = [b for b in bps if abs(b.alpha - 3.83994947770) < 1e-9]
    assert {b.word for b in twins} == {"RLR", "LRL"}  # the situation is still the same
    for b, c in zip(bps, bps[1:], strict=False):
        if c.alpha == b.alpha:  # simultaneous events: both report the limits of L itself
            assert (c.left, c.right) == (b.left, b.right), (b, c)
        elif c.alpha - b.alpha < 1e-8:  # L is continuous in between, and has no room to move
            assert _same_limit(c.left, b.right, 1e-3 * scale), (b, c)
    for b in bps:
        assert _same_limit(tour_length(TWIN, b.alpha + H)[0], b.right, 1e-4 * scale) or any(
            0 < c.alpha - b.alpha <= H for c in bps), b


@pytest.mark.parametrize("k", range(N))
def test_breakpoint_kinds_are_what_they_claim(k):
    p = _problems()[k]
    res = p["exact"]
    by_leg = {leg: np.array([b.alpha for b in res.breakpoints if b.leg == leg])
              for leg in ("inbound", "outbound")}
    for b in res.breakpoints:
        leg = ("inbound", "outbound").index(b.leg)
        w = WORDS.index(b.word)
        if b.kind != "wrap" and np.sum(gap(by_leg[b.leg], b.alpha) < CLUSTER) > 1:
            # coincides with another event of this leg (events within 1e-7 share their sides,
            # the widest of them): the sides are those of the group, not of this word
            continue
        tables = leg_tables(p, [b.alpha - H, b.alpha + H])[leg][:, w, :]
        exists = ~np.isnan(tables).any(axis=1)
        if b.kind == "appear":
            assert exists.tolist() == [False, True], b
        elif b.kind == "disappear":
            assert exists.tolist() == [True, False], b
        elif b.kind == "wrap":
            seg = ("first arc", "middle", "last arc").index(b.detail)
            assert b.word[seg] != "S", b
            assert exists.all(), b
            assert abs(tables[1, seg] - tables[0, seg]) > np.pi, (b, tables)
        else:
            others = by_leg[b.leg]
            if np.sum(gap(others, b.alpha) < CLUSTER) > 1:
                continue  # coincides with another event of this leg: sides not comparable
            lengths = leg_lengths(p, [b.alpha - H, b.alpha, b.alpha + H])[leg]
            before, after = np.argmin(lengths[0]), np.argmin(lengths[2])
            assert WORDS[after] == b.word and before != after, (b, lengths)
            at = lengths[1]
            assert abs(at[before] - at[after]) <= 1e-6 * max(1.0, p["radius"]), (b, at)


STEP = 1e-4
DENSE = np.arange(0.0, TWO_PI, STEP)


def _jump_locations(p, lo, hi, threshold):
    """Shrink cells with a big change of L onto where the change is, all cells at once.

    Each step keeps the half with the larger change. Where L is steep but continuous (beside a
    square-root appearance, say) the change fades below ``threshold`` and the cell is dropped
    (NaN); a discontinuity keeps its size down to adjacent floats, and its heading is returned.
    """

    def change(a, b):
        fa, fb = np.isfinite(a), np.isfinite(b)
        with np.errstate(invalid="ignore"):
            return np.where(fa & fb, np.abs(b - a), np.where(fa == fb, 0.0, np.inf))

    lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
    alive = np.ones(lo.shape, dtype=bool)
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if not ((mid > lo) & (mid < hi) & alive).any():
            break
        ya, ym, yb = tour_length(p, np.concatenate([lo, mid, hi])).reshape(3, -1)
        left, right = change(ya, ym), change(ym, yb)
        alive &= np.maximum(left, right) >= threshold
        go_left = left >= right
        lo, hi = np.where(go_left, lo, mid), np.where(go_left, mid, hi)
    return np.where(alive, 0.5 * (lo + hi), np.nan)


@pytest.mark.parametrize("k", range(N))
def test_L_is_smooth_between_breakpoints(k):
    """No jump of L on a 1e-4 grid, and no change of a leg's best word, away from breakpoints."""
    p = _problems()[k]
    res = p["exact"]
    scale = max(1.0, p["radius"])
    alphas = np.array([b.alpha for b in res.breakpoints])
    y = tour_length(p, DENSE)
    nxt = np.append(y[1:], y[0])
    fin, fin_next = np.isfinite(y), np.isfinite(nxt)
    with np.errstate(invalid="ignore"):
        change = np.where(fin & fin_next, np.abs(nxt - y), np.where(fin == fin_next, 0.0, np.inf))
    bound = np.append(DENSE[1:], TWO_PI)

    def near_breakpoint(lo, hi, which=alphas):
        if which.size == 0:
            return False
        inside = (which >= lo - 1e-6) & (which <= hi + 1e-6)
        return bool(inside.any() or (gap(which, lo) < 1e-6).any() or (gap(which, hi) < 1e-6).any())

    cells = np.nonzero(change > 1e-3 * scale)[0]
    cells = np.array([i for i in cells if not near_breakpoint(DENSE[i], bound[i])], dtype=int)
    if cells.size:
        where = _jump_locations(p, DENSE[cells], bound[cells], 1e-7 * scale)
        for i, at in zip(cells, where, strict=True):
            assert np.isnan(at) or bool((gap(alphas, at) < 1e-6).any()), (
                f"L jumps at alpha = {at!r} (from {y[i]!r} to {nxt[i]!r} on "
                f"[{DENSE[i]!r}, {bound[i]!r}]); no breakpoint reported within 1e-6"
            )
    # Every change of a leg's best word is a reported breakpoint of that leg.
    for leg, lengths in zip(("inbound", "outbound"), leg_lengths(p, DENSE), strict=True):
        legs_alpha = np.array([b.alpha for b in res.breakpoints if b.leg == leg])
        best = np.argmin(lengths, axis=1)
        finite = np.isfinite(lengths.min(axis=1))
        rows = np.arange(DENSE.size)
        nxt_rows = (rows + 1) % DENSE.size
        changed = (best != best[nxt_rows]) & finite & finite[nxt_rows]
        for i in np.nonzero(changed)[0]:
            wa, wb = best[i], best[nxt_rows[i]]
            # An exact tie of two words spelling the same path (an empty arc) is no change.
            d0 = lengths[i, wb] - lengths[i, wa]
            d1 = lengths[nxt_rows[i], wa] - lengths[nxt_rows[i], wb]
            if max(d0, d1) <= 1e-9 * scale:
                continue
            assert near_breakpoint(DENSE[i], bound[i], legs_alpha), (
                f"{leg}: best word {WORDS[wa]} -> {WORDS[wb]} on [{DENSE[i]!r}, {bound[i]!r}] "
                "with no breakpoint of that leg reported there"
            )
