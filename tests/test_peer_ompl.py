"""Agreement of the shortest length with an independent implementation: OMPL's DubinsStateSpace.

OMPL is a peer, not a copy: its code was written separately (Walker/Shkel-Lumelsky formulas in
C++), so agreement over a large random sample is strong evidence that no word, branch or sign is
wrong. The test is skipped when the OMPL bindings are not installed.
"""

from __future__ import annotations

import numpy as np
import pytest

import dubtour

pytestmark = pytest.mark.slow  # 150,000 pairs against OMPL

ob = pytest.importorskip("ompl.base")

RADII = (0.3, 1.0, 7.5, 250.0)
#: Per radius, pairs in each of the three regimes (near / in a box of +-3r / far up to 50r).
PER_REGIME = 12_500  # 4 radii x 3 regimes x 12 500 = 150 000 pairs


def ompl_lengths(q0: np.ndarray, q1: np.ndarray, radius: float) -> np.ndarray:
    """OMPL's shortest length for each pair (rows of q0, q1)."""
    space = ob.DubinsStateSpace(radius, False)  # False: not symmetric, i.e. the true shortest
    # Two states reused for every pair: never freeState them (it crashes OMPL 2.0.1's bindings).
    a = space.allocState()
    b = space.allocState()
    out = np.empty(len(q0))
    for i, (u, v) in enumerate(zip(q0.tolist(), q1.tolist(), strict=True)):
        a.setX(u[0])
        a.setY(u[1])
        a.setYaw(u[2])
        b.setX(v[0])
        b.setY(v[1])
        b.setYaw(v[2])
        out[i] = space.distance(a, b)
    return out


def random_pairs(rng: np.random.Generator, radius: float, n: int, regime: str):
    """n random pairs of states for one radius in one regime."""
    q0 = np.empty((n, 3))
    q0[:, :2] = rng.uniform(-3.0, 3.0, (n, 2)) * radius
    q0[:, 2] = rng.uniform(-np.pi, np.pi, n)
    q1 = np.empty((n, 3))
    if regime == "near":
        # Goal within a small fraction of a radius, at scales from 1e-6 r to 0.5 r.
        dist = radius * 10.0 ** rng.uniform(-6.0, np.log10(0.5), n)
        bearing = rng.uniform(-np.pi, np.pi, n)
        q1[:, 0] = q0[:, 0] + dist * np.cos(bearing)
        q1[:, 1] = q0[:, 1] + dist * np.sin(bearing)
    elif regime == "box":
        q1[:, :2] = rng.uniform(-3.0, 3.0, (n, 2)) * radius
    else:  # far
        dist = rng.uniform(4.0, 50.0, n) * radius
        bearing = rng.uniform(-np.pi, np.pi, n)
        q1[:, 0] = q0[:, 0] + dist * np.cos(bearing)
        q1[:, 1] = q0[:, 1] + dist * np.sin(bearing)
    q1[:, 2] = rng.uniform(-np.pi, np.pi, n)
    return q0, q1


@pytest.mark.parametrize("radius", RADII)
@pytest.mark.parametrize("regime", ["near", "box", "far"])
def test_shortest_length_agrees_with_ompl(radius, regime):
    rng = np.random.default_rng([int(radius * 10), len(regime)])
    q0, q1 = random_pairs(rng, radius, PER_REGIME, regime)
    ours = dubtour.shortest_length(q0, q1, radius)
    theirs = ompl_lengths(q0, q1, radius)
    assert ours.shape == theirs.shape == (PER_REGIME,)
    assert np.all(np.isfinite(ours))
    err = np.abs(ours - theirs) / (1.0 + theirs)
    worst = int(np.argmax(err))
    assert err[worst] <= 1e-9, (
        f"r={radius} {regime}: start {q0[worst].tolist()} goal {q1[worst].tolist()}: "
        f"dubtour {ours[worst]!r} vs OMPL {theirs[worst]!r}"
    )


def test_per_pair_radius_agrees_with_ompl():
    """The radius may be an array (one per pair): each pair must match OMPL at its own radius."""
    rng = np.random.default_rng(7)
    n_each = 2_000
    q0s, q1s, rs, theirs = [], [], [], []
    for radius in RADII:
        q0, q1 = random_pairs(rng, radius, n_each, "box")
        q0s.append(q0)
        q1s.append(q1)
        rs.append(np.full(n_each, radius))
        theirs.append(ompl_lengths(q0, q1, radius))
    q0, q1, r, theirs = map(np.concatenate, (q0s, q1s, rs, theirs))
    perm = rng.permutation(len(r))  # interleave radii so chunk boundaries mix them
    ours = dubtour.shortest_length(q0[perm], q1[perm], r[perm])
    np.testing.assert_allclose(ours, theirs[perm], rtol=1e-9, atol=1e-9)


def test_unwrapped_headings_agree_with_ompl():
    """Headings far outside [-pi, pi] are the same physical headings."""
    rng = np.random.default_rng(11)
    radius = 1.0
    q0, q1 = random_pairs(rng, radius, 5_000, "box")
    theirs = ompl_lengths(q0, q1, radius)
    turns = rng.integers(-200, 200, (2, len(q0)))
    q0[:, 2] += 2 * np.pi * turns[0]
    q1[:, 2] += 2 * np.pi * turns[1]
    ours = dubtour.shortest_length(q0, q1, radius)
    # A heading of ~1e3 rad carries ~1e-13 rad of representation error; allow for it.
    np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-9)
