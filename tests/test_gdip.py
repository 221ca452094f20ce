"""The generalised Dubins interval problem between disks against references written here.

Validity: the GDIP value is at most the kernel's shortest length between every sampled pair of
states (positions on and inside both disks x headings in both intervals), and at most what a
local search from the best samples reaches. Attained: the path it returns starts and ends in
the disks with headings in the intervals, and the kernel flies it at that length, so the value
is not below the true minimum either. Disk radii of 0 give the DIP exactly.
"""

from __future__ import annotations

import numpy as np
import pytest

from dubtour import InvalidParameterError, _core, shortest_length
from dubtour.gdip import GDIP_FAMILIES, gdip_shortest
from dubtour.interval import INTERVAL_TOL, interval_shortest

TWO_PI = 2.0 * np.pi


def random_pairs(rng, n):
    """Disk pairs of every kind: centres 0 to 8 r apart (some equal), radii 0 to 3 r (some 0,
    some tiny), half-widths 0 to pi (some 0, some tiny, some full turns). Columns of ``q0``
    and ``q1``: x, y, centre heading."""
    d = rng.choice([0.0, 1e-3, 0.3, 1.0, 2.0, 4.0, 8.0], n) * rng.random(n)
    ang = rng.uniform(0, TWO_PI, n)
    p0 = rng.uniform(-3, 3, (n, 2))
    q0 = np.column_stack([p0, rng.uniform(0, TWO_PI, n)])
    q1 = np.column_stack([p0 + d[:, None] * np.column_stack([np.cos(ang), np.sin(ang)]),
                          rng.uniform(0, TWO_PI, n)])

    def radii():
        return rng.choice([0.0, 1e-4, 0.1, 0.5, 1.0, 3.0], n) * rng.random(n)

    def halves():
        w = rng.choice([0.0, 1e-6, 0.05, 0.5, 1.5, np.pi], n) * rng.random(n)
        w[rng.random(n) < 0.08] = np.pi
        return w

    return q0, radii(), halves(), q1, radii(), halves()


def adversarial_pairs(rng, n):
    """Overlapping disks, one disk round the other's centre, rho >> r and rho << r."""
    q0, d0, w0, q1, d1, w1 = random_pairs(rng, n)
    gap = np.hypot(*(q1[:, :2] - q0[:, :2]).T)
    kind = rng.integers(0, 4, n)
    d1 = np.where(kind == 0, gap + rng.uniform(0.01, 1.0, n), d1)       # round the start
    d0 = np.where(kind == 1, 0.6 * gap + 0.1, d0)                        # overlapping
    d1 = np.where(kind == 1, 0.6 * gap + 0.1, d1)
    d0 = np.where(kind == 2, rng.uniform(5.0, 20.0, n), d0)              # rho >> r
    d1 = np.where(kind == 3, rng.uniform(1e-6, 1e-3, n), d1)             # rho << r
    return q0, d0, w0, q1, d1, w1


def inside(h, c, w):
    return np.abs((h - c + np.pi) % TWO_PI - np.pi) <= w + 2 * INTERVAL_TOL


def check_flown(q0, d0, w0, q1, d1, w1, g):
    """The returned path lies in the disks and intervals and the kernel flies its length."""
    scale = 1.0 + np.abs(q0[:, :2]).max(axis=1) + np.abs(q1[:, :2]).max(axis=1)
    assert np.all(np.isfinite(g.length))
    assert np.all(np.hypot(*(g.start[:, :2] - q0[:, :2]).T) <= d0 + 1e-9 * scale)
    assert np.all(np.hypot(*(g.goal[:, :2] - q1[:, :2]).T) <= d1 + 1e-9 * scale)
    assert np.all(inside(g.start[:, 2], q0[:, 2], w0))
    assert np.all(inside(g.goal[:, 2], q1[:, 2], w1))
    flown = shortest_length(g.start, g.goal, 1.0)
    # 1e-7: where the path is one arc ending a rounding error from tangency, the kernel's own
    # length moves by about the square root of the rounding unit when the pair is translated
    assert np.all(g.length <= flown + 1e-7 * scale)
    assert np.mean(np.abs(flown - g.length) <= 1e-9 * scale) > 0.99
    assert np.all(np.abs(flown - g.length) <= 1e-7 * scale)


def disk_samples(k_ring):
    """Unit-disk sample points: the centre, a ring at half radius and the boundary."""
    a = np.arange(k_ring) * TWO_PI / k_ring
    ring = np.column_stack([np.cos(a), np.sin(a)])
    return np.vstack([[0.0, 0.0], 0.5 * ring[::2], ring])


def grid_reference(q0, d0, w0, q1, d1, w1, k_ring=12, k_head=7):
    """Least kernel length per pair over positions in both disks x headings in both intervals
    (ends of the intervals included)."""
    unit = disk_samples(k_ring)
    s = np.linspace(-1.0, 1.0, k_head)
    m = len(unit)
    i0, i1, j0, j1 = (g.ravel() for g in np.meshgrid(np.arange(m), np.arange(m),
                                                     np.arange(k_head), np.arange(k_head),
                                                     indexing="ij"))
    out = np.empty(len(q0))
    for k in range(len(q0)):
        a = np.column_stack([q0[k, :2] + d0[k] * unit[i0], q0[k, 2] + w0[k] * s[j0]])
        b = np.column_stack([q1[k, :2] + d1[k] * unit[i1], q1[k, 2] + w1[k] * s[j1]])
        out[k] = shortest_length(a, b, 1.0).min()
    return out


def _states(q, d, w, x):
    """States of a disk end from parameters (angle, radial fraction, heading fraction)."""
    rad = d * np.clip(x[:, 1], 0.0, 1.0)
    xy = q[:2] + rad[:, None] * np.column_stack([np.cos(x[:, 0]), np.sin(x[:, 0])])
    return np.column_stack([xy, q[2] + w * np.clip(x[:, 2], -1.0, 1.0)])


def search_reference(rng, q0, d0, w0, q1, d1, w1, m=6000, top=6, rounds=50):
    """Dense random sampling (boundary points and interval ends favoured) and a random local
    search from the best samples: the least length found."""
    def params(count):
        x = np.column_stack([rng.uniform(0, TWO_PI, count),
                             np.where(rng.random(count) < 0.6, 1.0, np.sqrt(rng.random(count))),
                             rng.uniform(-1, 1, count)])
        ends = rng.random(count) < 0.3
        x[ends, 2] = rng.choice([-1.0, 1.0], int(ends.sum()))
        return x

    def cost(x):
        return shortest_length(_states(q0, d0, w0, x[:, :3]), _states(q1, d1, w1, x[:, 3:]),
                               1.0)

    x = np.hstack([params(m), params(m)])
    f = cost(x)
    best = float(f.min())
    for i in np.argsort(f)[:top]:
        cur, fc, step = x[i].copy(), f[i], 0.2
        for _ in range(rounds):
            trial = cur + step * rng.normal(size=(48, 6))
            ft = cost(trial)
            k = int(np.argmin(ft))
            if ft[k] < fc:
                cur, fc = trial[k], ft[k]
            else:
                step *= 0.7
        best = min(best, float(fc))
    return best


@pytest.mark.parametrize("make", [random_pairs, adversarial_pairs])
def test_flown_and_below_the_grid_reference(make):
    rng = np.random.default_rng(31)
    n = 1500
    q0, d0, w0, q1, d1, w1 = make(rng, n)
    g = gdip_shortest(q0, q1, 1.0, d0, d1, w0, w1)
    check_flown(q0, d0, w0, q1, d1, w1, g)
    ref = grid_reference(q0, d0, w0, q1, d1, w1)
    assert np.all(g.length <= ref + 1e-9 * (1.0 + ref))


def test_tight_against_a_local_search():
    """On random pairs the value is at most the search's best and, on most pairs, within
    3e-3 relative of it (the search stops short of the optimum on some)."""
    rng = np.random.default_rng(5)
    n = 120
    q0, d0, w0, q1, d1, w1 = random_pairs(rng, n)
    g = gdip_shortest(q0, q1, 1.0, d0, d1, w0, w1)
    ref = np.array([search_reference(rng, q0[k], d0[k], w0[k], q1[k], d1[k], w1[k])
                    for k in range(n)])
    assert np.all(g.length <= ref + 1e-9 * (1.0 + ref))
    close = (ref - g.length) <= 3e-3 * np.maximum(ref, 1.0)
    assert close.mean() >= 0.8, f"{close.mean():.2f} within 3e-3"


def test_zero_radii_are_the_interval_problem():
    rng = np.random.default_rng(8)
    q0, _, w0, q1, _, w1 = random_pairs(rng, 4000)
    g = gdip_shortest(q0, q1, 1.0, 0.0, 0.0, w0, w1)
    # interval.hpp's own solver (its corners by the scalar kernel), bit for bit
    out = [np.empty(len(q0)) for _ in range(3)]
    _core.interval_shortest(q0, w0, q1, w1, np.ones(1), *out, 0, True)
    assert np.array_equal(g.length, out[0])
    # and the batch driver behind dubtour.interval to rounding
    dip = interval_shortest(q0, q1, 1.0, w0, w1)
    assert np.allclose(g.length, dip.length, rtol=0, atol=1e-12)
    assert np.all(g.family == GDIP_FAMILIES.index("point"))


def test_families_that_win():
    """Every family with a free end or corners wins somewhere (each is needed as a candidate
    in some pair) on a large random set."""
    rng = np.random.default_rng(2)
    q0, d0, w0, q1, d1, w1 = random_pairs(rng, 20000)
    g = gdip_shortest(q0, q1, 1.0, d0, d1, w0, w1)
    won = {GDIP_FAMILIES[f] for f in np.unique(g.family)}
    assert {"empty", "arc_crossing", "line", "arc_straight", "csc", "arc_arc"} <= won


def test_growing_a_disk_never_lengthens():
    rng = np.random.default_rng(4)
    q0, d0, w0, q1, d1, w1 = random_pairs(rng, 2000)
    small = gdip_shortest(q0, q1, 1.0, d0, d1, w0, w1).length
    big = gdip_shortest(q0, q1, 1.0, d0 * 1.5 + 0.01, d1, w0, w1).length
    assert np.all(big <= small + 1e-9 * (1.0 + small))


def test_scalar_and_errors():
    p = gdip_shortest([0, 0, 0], [5, 0, 0], 1.0, 0.5, 1.0)
    assert p.length == pytest.approx(3.5)
    assert isinstance(p.length, float) and p.start.shape == (3,)
    with pytest.raises(InvalidParameterError, match="goal_within.*-1"):
        gdip_shortest([0, 0, 0], [5, 0, 0], 1.0, 0.0, -1.0)
    with pytest.raises(InvalidParameterError, match="start_half_width"):
        gdip_shortest([0, 0, 0], [5, 0, 0], 1.0, 0.0, 0.0, 4.0)
    with pytest.raises(InvalidParameterError, match="do not broadcast"):
        gdip_shortest(np.zeros((3, 3)), np.ones((2, 3)), 1.0)


def test_below_the_dip_between_sampled_points_where_c_c_with_a_free_end_wins():
    """Disks 1.5 to 3.5 r apart, narrow start intervals: where a C C ending with a free
    heading is the optimum (a turn-around too short for C S C), and the families with a free
    end are skipped by floors (gdip.hpp). The GDIP must be at or below the DIP
    (interval_shortest, exact in the headings) between sampled points of the two disks."""
    rng = np.random.default_rng(11)
    n = 8000
    p0 = rng.uniform(-4, 4, (n, 2))
    ang = rng.uniform(0, TWO_PI, n)
    d0 = rng.choice([0.0, 0.05, 0.5], n) * rng.random(n)
    d1 = rng.choice([0.05, 0.5, 1.5], n) * rng.random(n)
    p1 = p0 + (rng.uniform(1.5, 3.5, n) + d0 + d1)[:, None] * np.column_stack(
        [np.cos(ang), np.sin(ang)])
    w0 = rng.choice([0.0, 0.1], n) * rng.random(n)
    w1 = rng.choice([0.0, 0.1, 1.0], n) * rng.random(n)
    q0 = np.column_stack([p0, rng.uniform(0, TWO_PI, n)])
    q1 = np.column_stack([p1, rng.uniform(0, TWO_PI, n)])
    g = gdip_shortest(q0, q1, 1.0, d0, d1, w0, w1).length
    u0, u1 = disk_samples(8)[[0, *range(5, 13)]], disk_samples(24)[[0, *range(13, 37)]]
    i, j = (x.ravel() for x in np.meshgrid(np.arange(len(u0)), np.arange(len(u1)),
                                           indexing="ij"))
    m = len(i)
    a = np.concatenate([p0[:, None, :] + d0[:, None, None] * u0[i],
                        np.broadcast_to(q0[:, None, 2:], (n, m, 1))], axis=2).reshape(-1, 3)
    b = np.concatenate([p1[:, None, :] + d1[:, None, None] * u1[j],
                        np.broadcast_to(q1[:, None, 2:], (n, m, 1))], axis=2).reshape(-1, 3)
    dip = interval_shortest(a, b, 1.0, np.repeat(w0, m), np.repeat(w1, m)).length
    assert np.all(g <= dip.reshape(n, m).min(axis=1) + 1e-9)
