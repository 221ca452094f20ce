"""The Held-Karp first-touch bound over every order (dubtour.bound_cells_hk) against
references: the solver's free-order tours (flown, so at or above the optimum), the least over
every order of the fixed-order programme at the same cells (computed by
dubtour.bound_disks, one order at a time), a straight-line optimum, and the widened bound.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from test_within import random_instance

from dubtour import Target, solve_mission
from dubtour.bound_cells_hk import HK_TARGETS, free_order_disk_bound, held_karp_disk_bound
from dubtour.bound_disks import disk_order_bound
from dubtour.order import free_order_bound


def _instances():
    """Random 5-8 disk missions, with overlapping disks, the start inside a disk and a
    windowed disk among them."""
    rng = np.random.default_rng(41)
    out = []
    for case, n in enumerate((5, 6, 7, 8)):
        start, goal, targets = random_instance(rng, n)
        if case == 1:  # the start inside the first disk
            targets[0] = Target(0.3, -0.2, within=1.0)
        if case in (1, 2):  # a disk overlapping another
            t = targets[1]
            targets[2] = Target(t.x + 0.4, t.y - 0.3, within=max(0.6, t.within))
        if case in (0, 3):  # a windowed disk
            t = targets[0]
            targets[0] = Target(t.x, t.y, within=t.within, window=(1.0, 2.5))
        out.append((start, goal, targets))
    return out


@pytest.mark.parametrize("case", range(4))
def test_below_the_solvers_free_order_tour(case):
    """At or below a flown tour in the best order found, given a looser tour (the bound
    stops below the tour it is given, which would hide a bound above the optimum)."""
    start, goal, targets = _instances()[case]
    res = solve_mission(start, goal, targets, 1.0, order="optimize", bound=False)
    lb = held_karp_disk_bound(start, goal, targets, 1.0, 1.3 * res.length, time_limit=2.0)
    assert lb is not None and lb <= res.length + 1e-12, (case, lb, res.length)


def _instance_for_orders(kind: str):
    rng = np.random.default_rng(5)
    start, goal, targets = random_instance(rng, 4)
    if kind == "overlap":
        targets[1] = Target(targets[0].x + 0.5, targets[0].y, within=1.0)
        targets[2] = Target(0.2, 0.3, within=0.8)  # round the start
    if kind == "window":
        t = targets[2]
        targets[2] = Target(t.x, t.y, within=t.within, window=(-0.5, 1.0))
    return start, goal, targets


@pytest.mark.parametrize("kind", ["plain", "overlap", "window"])
def test_equals_the_least_fixed_order_programme_at_the_same_cells(kind):
    """Without refinement (the first cells), the recursion is the union of every order's
    layered programme (each order's paths, copies included, are the recursion's paths in
    that order), so its value is the least over the orders of disk_order_bound at its
    first cells: equal, up to rounding (the GDIP's margin grows with the largest coordinate
    of the batch of links priced together, so the two may differ by about 1e-8)."""
    start, goal, targets = _instance_for_orders(kind)
    upper = 200.0  # far above: neither value is capped
    hk = held_karp_disk_bound(start, goal, targets, 1.0, upper, rounds=0)
    each = min(disk_order_bound(start, goal, [targets[i] for i in p], 1.0, upper, rounds=0)
               for p in itertools.permutations(range(len(targets))))
    assert hk == pytest.approx(each, rel=1e-7, abs=1e-7)


def test_the_copies_keep_it_below_a_straight_line():
    """Overlapping disks round a straight line from the start (which is inside one): the
    optimum over every order is the line, 10. Without the copy transition the recursion
    must pay to enter disks it is already in, and goes above it (checked once by clearing
    the copy matrix of every round: 10.73 at the first cells, 11.90 = the cap after 8
    rounds, so this test fails)."""
    start, goal = (0.0, 0.0, 0.0), (10.0, 0.0, 0.0)
    ts = [Target(4.5, 0.8, within=1.0), Target(0.3, 0.2, within=1.0),
          Target(4.0, 0.5, within=1.0), Target(4.2, 1.2, within=1.5),
          Target(8.0, -0.4, within=0.5)]
    lb = held_karp_disk_bound(start, goal, ts, 1.0, upper=12.0, rounds=8, time_limit=60.0)
    assert 8.5 <= lb <= 10.0  # and rising: 7.24 at the first cells


def test_tighter_than_the_widened_bound_at_eight_targets():
    rng = np.random.default_rng(8)
    xy = np.column_stack([rng.uniform(0, 16, 8), rng.uniform(0, 10, 8)])
    ts = [Target(float(x), float(y), within=0.5) for x, y in xy]
    res = solve_mission((0, 0, 0), None, ts, 1.0, order="optimize")
    old = free_order_bound((0, 0, 0), (0, 0, 0), ts, 1.0)
    hk = held_karp_disk_bound((0, 0, 0), None, ts, 1.0, res.length, rounds=2)
    assert old < hk <= res.length
    assert res.length - hk < 0.7 * (res.length - old)
    # what solve_mission reports: the larger of the two, refined for its budget
    assert hk - 1e-9 <= res.lower_bound <= res.length


def test_where_it_applies():
    ts = [Target(2.0 * k, 1.0, within=0.5) for k in range(HK_TARGETS + 1)]
    assert held_karp_disk_bound((0, 0, 0), None, ts, 1.0, 50.0) is None  # 11 > 10
    assert held_karp_disk_bound(None, None, ts[:3], 1.0, 50.0) is None  # closed: not built
    assert held_karp_disk_bound((0, 0, 0), None, [], 1.0, 50.0) is None
    assert free_order_disk_bound((0, 0, 0), None, ts, 1.0, 50.0) is None


def test_the_compiled_min_plus_product_against_broadcasting():
    """_minplus (the compiled loop, which skips rows of inf) against NumPy's broadcast, on
    matrices with inf entries, whole inf rows, empty sides and non-contiguous views."""
    from dubtour.bound_cells_hk import _minplus

    rng = np.random.default_rng(5)
    for m, k, n in ((7, 5, 9), (1, 1, 1), (30, 12, 4), (0, 3, 2), (3, 0, 2), (4, 3, 0)):
        x = rng.uniform(0, 10, (m, k))
        y = rng.uniform(0, 10, (k, n))
        x[rng.random((m, k)) < 0.3] = np.inf
        y[rng.random((k, n)) < 0.3] = np.inf
        if m > 2:
            x[1] = np.inf
        want = np.min(x[:, :, None] + y[None, :, :], axis=1, initial=np.inf)
        assert np.array_equal(_minplus(x, y), want)
        assert np.array_equal(_minplus(np.asfortranarray(x), y[:, ::-1])[:, ::-1], want)


def _random_net(rng, n: int):
    """A random net in _net's layout: a random number of cells per target (some none, as
    after the refinement drops a target's cells), links with inf entries, zeros and ties,
    random copies and GDIP flags."""
    from dubtour.bound_cells_hk import _Net

    sizes = rng.integers(0, 6, n)
    sizes[rng.integers(n)] = max(1, sizes[0])
    owner = np.concatenate([[-1], *[np.full(k, t) for t, k in enumerate(sizes)], [-2]])
    N = len(owner)
    L = np.round(rng.uniform(0, 5, (N, N)), 1)  # rounded: ties between paths
    L[rng.random((N, N)) < 0.2] = np.inf
    L[rng.random((N, N)) < 0.05] = 0.0
    L[owner[:, None] == owner[None, :]] = np.inf
    L[:, 0] = np.inf
    L[-1] = np.inf
    copy = rng.random((N, n)) < 0.3
    copy[owner[:, None] == np.arange(n)[None, :]] = False
    copy[-1] = False
    cols = [np.flatnonzero(owner == t) for t in range(n)]
    off = np.cumsum([1] + [int(k) for k in sizes]).astype(np.int64)
    return _Net(np.arange(N), cols, L, rng.random((N, N)) < 0.5, copy, off)


def _passes(net, n: int, hint, target: float, oracle: bool = False):
    """F and G of the compiled passes (or the NumPy oracle's) with this pruning."""
    from dubtour.bound_cells_hk import _backward, _backward_np, _forward, _forward_np, _steps

    if oracle:
        steps = _steps(n)
        F = _forward_np(net, n, steps, hint, target)
        return F, _backward_np(net, n, steps, F, target)
    F = _forward(net, n, hint, target)
    return F, _backward(net, n, F, target)


@pytest.mark.parametrize("n", [1, 2, 3, 5, 7])
def test_the_compiled_recursion_equals_the_numpy_one(n):
    """The compiled forward and backward passes and the links to price (_forward,
    _backward, _needed) against the NumPy passes they replaced (kept as the oracle), to the
    bit, on random nets: whole targets without cells, inf links, zero links and ties;
    without pruning, and pruned at a target with random hints (some inf)."""
    from dubtour.bound_cells_hk import _needed, _needed_np, _steps

    rng = np.random.default_rng(100 + n)
    steps = _steps(n)
    for _ in range(6):
        net = _random_net(rng, n)
        shape = (1 << n, len(net.ids))
        F, G = _passes(net, n, np.zeros(shape), np.inf)
        value = float(np.min(F[-1] + net.L[:, -1]))
        hint = rng.uniform(0, 4, shape)
        hint[rng.random(shape) < 0.1] = np.inf
        cases = [(np.zeros(shape), np.inf)] + ([(hint, value + 1.0), (np.zeros(shape), value),
                                                (hint, value + 3.0)]
                                               if np.isfinite(value) else [])
        for h, target in cases:
            F, G = _passes(net, n, h, target)
            want_F, want_G = _passes(net, n, h, target, oracle=True)
            assert np.array_equal(F, want_F) and np.array_equal(G, want_G)
            if not np.isfinite(value):
                continue
            for level in (value, value + 0.5, value + 2.0):
                assert np.array_equal(_needed(net, F, G, level),
                                      np.nonzero(_needed_np(net, steps, F, G, level)))


@pytest.mark.parametrize("n", [2, 4, 6])
def test_the_pruning_keeps_every_state_below_the_target(n):
    """Pruned with a hint at or below each state's rest (here the exact one: G of the
    unpruned passes), every state whose least tour (unpruned F + G) is below the target
    keeps its F and G to the bit, so the value and each cell's least tour below the target
    are the unpruned ones; and the pruning does cut states (it is not a no-op)."""
    rng = np.random.default_rng(7 + n)
    cut = 0
    for _ in range(8):
        net = _random_net(rng, n)
        shape = (1 << n, len(net.ids))
        F0, G0 = _passes(net, n, np.zeros(shape), np.inf)
        value = float(G0[0, 0])
        if not np.isfinite(value):
            continue
        for target in (value + 0.3, value + 1.5):
            F, G = _passes(net, n, G0, target)
            below = F0 + G0 < target
            assert G[0, 0] == value
            assert np.array_equal(F[below], F0[below]) and np.array_equal(G[below], G0[below])
            assert np.all(F[1:-1][~below[1:-1]] == np.inf)  # sizes 1 to n - 1: pruned
            t0, t = np.min(F0 + G0, axis=0), np.min(F + G, axis=0)
            assert np.array_equal(t[t0 < target], t0[t0 < target])
            assert np.all(t[t0 >= target] >= target)
            cut += int(np.sum(np.isfinite(F0) & ~np.isfinite(F)))
    assert cut > 0


def test_the_compiled_recursion_on_a_refined_net():
    """The same equality on a real net after a few rounds of refinement (cells of every
    target, copies from overlapping disks, links partly GDIP-priced)."""
    from dubtour.bound_cells_hk import (
        _backward,
        _backward_np,
        _forward,
        _forward_np,
        _hint,
        _needed,
        _needed_np,
        _net,
        _refine,
        _solve,
        _steps,
    )
    from dubtour.bound_disks import _first_cells, _Prices

    start, goal, targets = _instances()[1]
    n = len(targets)
    spec, cells, s, g, live = _first_cells(start, goal, targets)
    prices, steps, net = _Prices(cells, 1.0), _steps(n), None
    for _ in range(3):
        net = _net(cells, spec, live, s, g, prices, net)
        res = _solve(net, n, prices, 1e9)
        live = _refine(cells, spec, net, live, res.through, 1e9, 1.0)
    net = _net(cells, spec, live, s, g, prices, net)
    assert net.copy.any()
    hint = _hint(net, n, res)
    for h, target in ((np.zeros_like(hint), np.inf), (hint, 1.02 * res.value)):
        F = _forward(net, n, h, target)
        G = _backward(net, n, F, target)
        want = _forward_np(net, n, steps, h, target)
        assert np.array_equal(F, want)
        assert np.array_equal(G, _backward_np(net, n, steps, want, target))
        value = float(G[0, 0])
        for level in (value, value * 1.01, value * 1.1):
            assert np.array_equal(_needed(net, F, G, level),
                                  np.nonzero(_needed_np(net, steps, F, G, level)))


@pytest.mark.parametrize("case", [0, 1, 3])
def test_the_parents_floors_leave_the_rounds_values_unchanged(case, monkeypatch):
    """A new cell's links start at its parent's (HK_PARENT_FLOORS) instead of the cheap
    floors. Every link a tour below the target could use is GDIP-priced either way, so the
    value after each number of rounds is the same (up to the GDIP's margin, which depends
    on the batch): a floor taken from the wrong pair of parents would show here."""
    import dubtour.bound_cells_hk as hk

    start, goal, targets = _instances()[case]
    upper = 1.3 * solve_mission(start, goal, targets, 1.0, order="optimize",
                                bound=False).length
    for rounds in (2, 5):
        got = hk.held_karp_disk_bound(start, goal, targets, 1.0, upper, rounds=rounds,
                                      time_limit=100.0)
        monkeypatch.setattr(hk, "HK_PARENT_FLOORS", False)
        want = hk.held_karp_disk_bound(start, goal, targets, 1.0, upper, rounds=rounds,
                                       time_limit=100.0)
        monkeypatch.setattr(hk, "HK_PARENT_FLOORS", True)
        assert got == pytest.approx(want, rel=0, abs=1e-6), (rounds, got, want)


@pytest.mark.parametrize("case", [0, 1, 2])
def test_the_last_rounds_hint_leaves_the_rounds_values_unchanged(case, monkeypatch):
    """Each round's passes are pruned with the last round's G at each node's cell or its
    parent (_hint). That G is at or below the rest of every tour below the target, so the
    states such tours pass are kept and each round's value is the one without that hint
    (zero: pruning only where F alone reaches the target): a hint taken from the wrong
    cells would show here."""
    import dubtour.bound_cells_hk as hk

    start, goal, targets = _instances()[case]
    upper = 1.05 * solve_mission(start, goal, targets, 1.0, order="optimize",
                                 bound=False).length
    for rounds in (3, 6):
        got = hk.held_karp_disk_bound(start, goal, targets, 1.0, upper, gap=0.0,
                                      rounds=rounds, time_limit=100.0)
        with monkeypatch.context() as m:
            m.setattr(hk, "_hint", lambda net, n, last: np.zeros(
                (1 << n, len(net.ids))))
            want = hk.held_karp_disk_bound(start, goal, targets, 1.0, upper, gap=0.0,
                                           rounds=rounds, time_limit=100.0)
        assert got == pytest.approx(want, rel=0, abs=1e-9), (rounds, got, want)


def test_the_compiled_inheritance_against_numpy_gathers():
    """hk_cells_inherit (a new net's links from the last net's, at each node's own or its
    parent's position) against NumPy's gather, with inf links; fresh nodes are never
    GDIP-priced; a position outside the last net is refused."""
    from dubtour import _core

    rng = np.random.default_rng(3)
    M, N = 40, 57
    Lp = rng.uniform(0, 5, (M, M))
    Lp[rng.random((M, M)) < 0.2] = np.inf
    ep = rng.random((M, M)) < 0.5
    src = rng.integers(0, M, N).astype(np.int64)
    fresh = rng.random(N) < 0.3
    L, exact = np.empty((N, N)), np.empty((N, N), dtype=bool)
    _core.hk_cells_inherit(Lp, ep, src, fresh, L, exact)
    assert np.array_equal(L, Lp[np.ix_(src, src)])
    assert np.array_equal(exact, ep[np.ix_(src, src)] & ~fresh[:, None] & ~fresh[None, :])
    src[5] = M
    with pytest.raises(ValueError, match="src"):
        _core.hk_cells_inherit(Lp, ep, src, fresh, L, exact)
