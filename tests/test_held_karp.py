"""The compiled Held–Karp programme over orders against a brute force over every permutation.

The oracle: for each permutation of the targets, the best nodes by a layered shortest path
written here (for a closed tour, one per node of the first target); the minimum over the
permutations is the optimum. Small instances also by enumerating every node choice.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from dubtour import _core
from dubtour.errors import InvalidParameterError
from dubtour.order import EXACT_OPEN_TARGETS, EXACT_TARGETS, Graph, exact_order


def random_instance(rng, n: int, closed: bool, inf_share: float = 0.2):
    """A random asymmetric GTSP: 1 to 4 nodes per target, node ids numbered target by target."""
    sizes = rng.integers(1, 5, n)
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    N = int(offsets[-1])
    target = np.repeat(np.arange(n), sizes)
    link = rng.uniform(0.5, 10.0, (N, N))
    link[rng.random((N, N)) < inf_share] = np.inf
    link[target[:, None] == target[None, :]] = np.inf
    first = last = None
    if not closed:
        first = rng.uniform(0.5, 10.0, N)
        last = rng.uniform(0.5, 10.0, N)
        first[rng.random(N) < inf_share] = np.inf
        last[rng.random(N) < inf_share] = np.inf
    return offsets, link, first, last


def nodes_of(offsets, i):
    return np.arange(offsets[i], offsets[i + 1])


def best_for_order(offsets, link, first, last, order) -> float:
    """The layered shortest path through the nodes of ``order`` (closed: from each source)."""
    layers = [nodes_of(offsets, i) for i in order]
    sources = [None] if first is not None else list(layers[0])
    best = np.inf
    for s in sources:
        cost = first[layers[0]] if s is None else np.array([0.0])
        prev = layers[0] if s is None else np.array([s])
        for layer in layers[1:]:
            cost = np.min(cost[:, None] + link[np.ix_(prev, layer)], axis=0)
            prev = layer
        end = last[prev] if s is None else link[prev, s]
        best = min(best, float(np.min(cost + end)))
    return best


def brute_force(offsets, link, first, last) -> float:
    n = len(offsets) - 1
    if first is None:  # a cycle: target 0 first, the rest in every order
        perms = ([0, *p] for p in itertools.permutations(range(1, n)))
    else:
        perms = (list(p) for p in itertools.permutations(range(n)))
    return min(best_for_order(offsets, link, first, last, p) for p in perms)


def every_choice(offsets, link, first, last) -> float:
    """Every order and every node of every target, summed leg by leg."""
    n = len(offsets) - 1
    best = np.inf
    for perm in itertools.permutations(range(n)):
        if first is None and perm[0] != 0:
            continue
        for pick in itertools.product(*(nodes_of(offsets, i) for i in perm)):
            legs = sum(link[a, b] for a, b in itertools.pairwise(pick))
            ends = link[pick[-1], pick[0]] if first is None else first[pick[0]] + last[pick[-1]]
            best = min(best, legs + ends)
    return best


def tour_cost(link, first, last, nodes) -> float:
    legs = sum(link[a, b] for a, b in itertools.pairwise(nodes))
    if first is None:
        return legs + link[nodes[-1], nodes[0]]
    return legs + first[nodes[0]] + last[nodes[-1]]


def check(offsets, link, first, last, optimum):
    n = len(offsets) - 1
    length, order, nodes = _core.held_karp_order(link, offsets, first, last)
    if not np.isfinite(optimum):
        assert length == np.inf and len(order) == 0
        return
    assert length == pytest.approx(optimum, rel=1e-12, abs=0.0)
    assert sorted(order.tolist()) == list(range(n))
    if first is None:
        assert order[0] == 0
    target = np.repeat(np.arange(n), np.diff(offsets))
    assert target[nodes].tolist() == order.tolist()
    assert tour_cost(link, first, last, nodes) == pytest.approx(length, rel=1e-12, abs=0.0)
    assert best_for_order(offsets, link, first, last, order) == pytest.approx(length, rel=1e-12)


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6])
def test_matches_brute_force_over_permutations(n, closed):
    if closed and n == 1:
        pytest.skip("a closed tour of one target is its loop (exact_order prices it)")
    rng = np.random.default_rng(100 * n + closed)
    finite = 0
    for _ in range(6 if n < 6 else 3):
        offsets, link, first, last = random_instance(rng, n, closed)
        optimum = brute_force(offsets, link, first, last)
        finite += np.isfinite(optimum)
        check(offsets, link, first, last, optimum)
    assert finite > 0  # the instances are not all infeasible


@pytest.mark.parametrize("closed", [False, True])
def test_matches_every_node_choice(closed):
    rng = np.random.default_rng(7 + closed)
    for n in (2, 3, 4):
        offsets, link, first, last = random_instance(rng, n, closed, inf_share=0.1)
        check(offsets, link, first, last, every_choice(offsets, link, first, last))


def test_no_tour_is_inf():
    offsets, link, first, last = random_instance(np.random.default_rng(3), 4, False)
    first[:] = np.inf
    length, order, nodes = _core.held_karp_order(link, offsets, first, last)
    assert length == np.inf and len(order) == 0 and len(nodes) == 0


def test_threads_give_the_same_answer():
    offsets, link, first, last = random_instance(np.random.default_rng(5), 7, True, 0.0)
    one = _core.held_karp_order(link, offsets, None, None, workers=1)
    two = _core.held_karp_order(link, offsets, None, None, workers=2)
    assert one[0] == two[0] and one[1].tolist() == two[1].tolist()


def as_graph(offsets, link, first, last, rng) -> Graph:
    """The instance as an order Graph with its node ids shuffled (targets not contiguous)."""
    N = int(offsets[-1])
    n = len(offsets) - 1
    ids = rng.permutation(N)  # new id of old node u
    inv = np.argsort(ids)
    target = np.repeat(np.arange(n), np.diff(offsets))[inv]
    nodes = [np.sort(ids[nodes_of(offsets, i)]) for i in range(n)]
    relink = link[np.ix_(inv, inv)]
    ends = [None if e is None else e[inv] for e in (first, last)]
    segment = rng.uniform(0.0, 1.0, n)
    return Graph(target, np.zeros(N), nodes, relink, *ends, segment, np.full(N, np.inf))


@pytest.mark.parametrize("closed", [False, True])
def test_exact_order_on_shuffled_nodes(closed):
    rng = np.random.default_rng(11 + closed)
    for n in (2, 4, 5):
        offsets, link, first, last = random_instance(rng, n, closed, inf_share=0.05)
        graph = as_graph(offsets, link, first, last, rng)
        length, order = exact_order(graph)
        optimum = brute_force(offsets, link, first, last)
        assert length == pytest.approx(optimum + graph.fixed, rel=1e-12)
        assert best_for_order(offsets, link, first, last, order) + graph.fixed == \
            pytest.approx(length, rel=1e-12)


@pytest.mark.parametrize("closed", [False, True])
def test_refuses_sizes_beyond_the_callers_limits(closed):
    n = (EXACT_TARGETS if closed else EXACT_OPEN_TARGETS) + 1
    offsets = np.arange(n + 1, dtype=np.int64)
    link = np.ones((n, n))
    ends = [None, None] if closed else [np.ones(n), np.ones(n)]
    with pytest.raises(ValueError, match=f"{n} targets"):
        _core.held_karp_order(link, offsets, *ends)
    graph = Graph(np.arange(n), np.zeros(n), [np.array([i]) for i in range(n)], link, *ends,
                  np.zeros(n), np.full(n, np.inf))
    with pytest.raises(InvalidParameterError, match=f"targets: {n} targets"):
        exact_order(graph)
    assert (_core.HELD_KARP_OPEN_TARGETS, _core.HELD_KARP_CLOSED_TARGETS) == \
        (EXACT_OPEN_TARGETS, EXACT_TARGETS)
