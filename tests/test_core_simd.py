"""The SIMD batch kernel of ``_core.shortest`` against the scalar reference kernel.

Every SIMD level this CPU runs is checked on more than 10^6 pairs, about half adversarial
(near-tangent circles, coincident circles, coincident positions, arcs of exactly 0 and 2 pi,
headings up to +-1e5, radii from 1e-3 to 1e3, CCC words at the edge of existence): lengths
within 1e-12 (1 + L) of the scalar kernel and of the same kind (absent words give inf in
both). The approximations' own error bounds (sin, cos, atan2, acos) are checked densely
against long-double libm.

The module is loaded from the package when it imports, else straight from the built
extension next to the sources (a development build, while the package is being ported).
"""

from __future__ import annotations

import glob
import importlib.util
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest


def _load_core():
    try:
        from dubtour import _core

        return _core
    except Exception:  # noqa: BLE001 - the package may not import yet; the module alone does
        pass
    # the extension file itself: from the installed package (found without running its
    # __init__), else from a development build next to the sources
    dirs = [pathlib.Path(__file__).resolve().parents[1] / "src" / "dubtour"]
    spec = importlib.util.find_spec("dubtour")
    if spec is not None and spec.submodule_search_locations:
        dirs = [pathlib.Path(d) for d in spec.submodule_search_locations] + dirs
    found = [f for d in dirs for f in sorted(glob.glob(str(d / "_core*.so")))]
    if not found:
        pytest.skip("dubtour._core is not built", allow_module_level=True)
    spec = importlib.util.spec_from_file_location("_core", found[0])
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


core = _load_core()
LEVELS = [lvl for lvl in core.simd_levels() if lvl != "scalar"]
ALL = np.ones(6, dtype=bool)
TWO_PI = 2.0 * np.pi
BOUND = 1e-12


def shortest(q0, q1, r, allowed=ALL, simd="scalar", workers=1):
    out = np.empty(max(len(q0), len(q1)))
    core.shortest(np.ascontiguousarray(q0, dtype=float), np.ascontiguousarray(q1, dtype=float),
                  np.atleast_1d(np.asarray(r, dtype=float)), allowed, out, workers, simd)
    return out


# ---- pairs ---------------------------------------------------------------------------------

def _states(x, y, h):
    return np.column_stack([x, y, h])


def random_pairs(rng, n, half_width, hmax=np.pi, r=None):
    """Positions uniform in a square of half-width half_width radii, headings in +-hmax."""
    if r is None:
        r = 10.0 ** rng.uniform(-3, 3, n)
    w = half_width * r

    def one():
        return _states(rng.uniform(-w, w), rng.uniform(-w, w), rng.uniform(-hmax, hmax, n))

    return one(), one(), r


def _circle_state(cx, cy, phi, r, left):
    """A state on the circle of centre (cx, cy), radius r, heading phi along it (left: CCW)."""
    if left:
        return _states(cx + r * np.sin(phi), cy - r * np.cos(phi), phi)
    return _states(cx - r * np.sin(phi), cy + r * np.cos(phi), phi)


def _centre(q, r, left):
    s = 1.0 if left else -1.0
    return q[:, 0] - s * r * np.sin(q[:, 2]), q[:, 1] + s * r * np.cos(q[:, 2])


def circles_at(rng, n, factor, first_left, second_left):
    """Pairs whose start circle (left or right) and goal circle are factor * r apart: tangent
    opposite circles at factor 2 (LSR/RSL p = 0), CCC existence at factor 4, coincident
    same-side circles at factor 0."""
    r = 10.0 ** rng.uniform(-3, 3, n)
    q0 = _states(rng.uniform(-5, 5, n) * r, rng.uniform(-5, 5, n) * r,
                 rng.uniform(-np.pi, np.pi, n))
    cx, cy = _centre(q0, r, first_left)
    psi = rng.uniform(-np.pi, np.pi, n)
    gx, gy = cx + factor * r * np.cos(psi), cy + factor * r * np.sin(psi)
    q1 = _circle_state(gx, gy, rng.uniform(-np.pi, np.pi, n), r, second_left)
    return q0, q1, r


def _near(rng, n, centre):
    """centre (1 + eps) with eps of either sign, log-uniform from 1e-15 to 1e-2, and 0."""
    eps = np.where(rng.random(n) < 0.5, -1.0, 1.0) * 10.0 ** rng.uniform(-15, -2, n)
    eps[rng.random(n) < 0.05] = 0.0
    return centre * (1.0 + eps)


def adversarial_pairs(rng, n):
    """Mixtures of the kernel's edge cases, 11 n / 12 pairs (see the module docstring)."""
    parts = []
    m = n // 12
    for first, second, centre in ((True, False, 2.0), (False, True, 2.0), (True, True, 4.0),
                                  (False, False, 4.0)):
        # near-tangent opposite circles (LSR/RSL) and same-side circles 4 r apart (CCC)
        r = 10.0 ** rng.uniform(-3, 3, m)
        q0 = _states(rng.uniform(-5, 5, m) * r, rng.uniform(-5, 5, m) * r,
                     rng.uniform(-np.pi, np.pi, m))
        cx, cy = _centre(q0, r, first)
        psi = rng.uniform(-np.pi, np.pi, m)
        k = _near(rng, m, centre)
        q1 = _circle_state(cx + k * r * np.cos(psi), cy + k * r * np.sin(psi),
                           rng.uniform(-np.pi, np.pi, m), r, second)
        parts.append((q0, q1, r))
    for left in (True, False):
        # coincident same-side circles (the goal on the start's circle), exactly and nearly
        r = 10.0 ** rng.uniform(-3, 3, m)
        q0 = _states(rng.uniform(-5, 5, m) * r, rng.uniform(-5, 5, m) * r,
                     rng.uniform(-np.pi, np.pi, m))
        cx, cy = _centre(q0, r, left)
        off = np.where(rng.random(m) < 0.5, 0.0, 10.0 ** rng.uniform(-14, -6, m)) * r
        psi = rng.uniform(-np.pi, np.pi, m)
        q1 = _circle_state(cx + off * np.cos(psi), cy + off * np.sin(psi),
                           rng.uniform(-np.pi, np.pi, m), r, left)
        parts.append((q0, q1, r))
    # coincident positions, random headings (and identical states: L = 0)
    r = 10.0 ** rng.uniform(-3, 3, m)
    q0 = _states(rng.uniform(-5, 5, m) * r, rng.uniform(-5, 5, m) * r,
                 rng.uniform(-np.pi, np.pi, m))
    q1 = q0.copy()
    change = rng.random(m) < 0.8
    q1[change, 2] = rng.uniform(-np.pi, np.pi, change.sum())
    parts.append((q0, q1, r))
    # straight lines: t and q exactly 0 (or a hair off, either side), so 0 or 2 pi arcs
    r = 10.0 ** rng.uniform(-3, 3, m)
    q0 = _states(rng.uniform(-5, 5, m) * r, rng.uniform(-5, 5, m) * r, np.zeros(m))
    dist = rng.uniform(0, 20, m) * r
    th = rng.uniform(-np.pi, np.pi, m)
    q1 = _states(q0[:, 0] + dist * np.cos(th), q0[:, 1] + dist * np.sin(th), th)
    q0[:, 2] = np.arctan2(q1[:, 1] - q0[:, 1], q1[:, 0] - q0[:, 0])
    q1[:, 2] = q0[:, 2]
    wiggle = rng.random(m) < 0.5
    q1[wiggle, 2] += rng.choice([-1, 1], wiggle.sum()) * 10.0 ** rng.uniform(-16, -9,
                                                                              wiggle.sum())
    parts.append((q0, q1, r))
    # full turns: the goal is the start turned by k 2 pi (exactly, in double)
    r = 10.0 ** rng.uniform(-3, 3, m)
    q0 = _states(rng.uniform(-5, 5, m) * r, rng.uniform(-5, 5, m) * r,
                 rng.uniform(-np.pi, np.pi, m))
    q1 = q0.copy()
    q1[:, 2] += TWO_PI * rng.integers(-3, 4, m)
    parts.append((q0, q1, r))
    # CCC middle arcs of nearly pi and nearly 2 pi, far pairs, and tiny and huge radii
    q0, q1, r = random_pairs(rng, m, 2.0)
    parts.append((q0, q1, r))
    q0, q1, r = random_pairs(rng, m, 1000.0)
    parts.append((q0, q1, r))
    q0 = np.concatenate([p[0] for p in parts])
    q1 = np.concatenate([p[1] for p in parts])
    r = np.concatenate([p[2] for p in parts])
    return q0, q1, r


def with_large_headings(rng, q0, q1, fraction=0.5, hmax=1e5):
    """A fraction of the pairs turned by whole turns (up to |h| <= hmax); the same geometry."""
    q0, q1 = q0.copy(), q1.copy()
    n = len(q0)
    pick = rng.random(n) < fraction
    for q in (q0, q1):
        k = np.floor(rng.uniform(-hmax, hmax, n) / TWO_PI)
        q[pick, 2] += k[pick] * TWO_PI
        np.clip(q[:, 2], -hmax, hmax, out=q[:, 2])
    return q0, q1


def check_against_scalar(q0, q1, r, simd, allowed=ALL):
    ref = shortest(q0, q1, r, allowed)
    out = shortest(q0, q1, r, allowed, simd=simd)
    finite = np.isfinite(ref)
    assert np.array_equal(np.isfinite(out), finite), "a word's existence differs"
    assert np.array_equal(ref[~finite], out[~finite])
    err = np.abs(out[finite] - ref[finite]) / (1.0 + ref[finite])
    worst = int(np.argmax(err)) if err.size else 0
    assert err.size == 0 or err[worst] <= BOUND, (
        f"{simd}: |dL| / (1 + L) = {err[worst]:.3e} at pair {np.flatnonzero(finite)[worst]}")
    return float(err.max()) if err.size else 0.0


@pytest.fixture(scope="module")
def million():
    """1.15 million pairs: 550k adversarial, 600k random (near and far); half of each with
    headings turned up to +-1e5."""
    rng = np.random.default_rng(20261215)
    qa0, qa1, ra = adversarial_pairs(rng, 600_000)
    qn0, qn1, rn = random_pairs(rng, 300_000, 3.0)
    qf0, qf1, rf = random_pairs(rng, 300_000, 50.0)
    q0 = np.concatenate([qa0, qn0, qf0])
    q1 = np.concatenate([qa1, qn1, qf1])
    r = np.concatenate([ra, rn, rf])
    q0, q1 = with_large_headings(rng, q0, q1)
    return q0, q1, r


def test_levels_are_reported():
    assert core.simd_level() in core.simd_levels()
    assert core.simd_levels()[:2] == ["scalar", "baseline"]


@pytest.mark.slow
@pytest.mark.parametrize("simd", LEVELS)
def test_simd_matches_scalar_on_a_million_pairs(million, simd):
    q0, q1, r = million
    assert len(q0) >= 10**6
    check_against_scalar(q0, q1, r, simd)


@pytest.mark.parametrize("simd", LEVELS)
def test_simd_matches_scalar_for_word_subsets(simd):
    rng = np.random.default_rng(5)
    q0, q1, r = adversarial_pairs(rng, 60_000)
    q0, q1 = with_large_headings(rng, q0, q1, fraction=0.3)
    for bits in (0b000001, 0b000010, 0b000100, 0b001000, 0b010000, 0b100000, 0b001111,
                 0b110000, 0b101010, 0b010101, 0b000000):
        allowed = np.array([(bits >> w) & 1 for w in range(6)], dtype=bool)
        check_against_scalar(q0, q1, r, simd, allowed)


@pytest.mark.parametrize("simd", LEVELS)
def test_simd_matches_scalar_with_moderate_headings(simd):
    """Headings of tens to hundreds of radians: where a block takes the checked path and where
    its roundings of theta - h are small enough to be counted instead of checked."""
    rng = np.random.default_rng(7)
    q0, q1, r = adversarial_pairs(rng, 240_000)
    for hmax in (70.0, 300.0, 3000.0):
        a0, a1 = with_large_headings(rng, q0, q1, fraction=0.7, hmax=hmax)
        check_against_scalar(a0, a1, r, simd)


@pytest.mark.parametrize("simd", LEVELS)
def test_broadcast_rows_and_odd_lengths(simd):
    """One start for every goal, one radius for all, and lengths that leave a scalar tail."""
    rng = np.random.default_rng(9)
    for n in (1, 7, 8, 9, 15, 17, 1001):
        _, q1, _ = random_pairs(rng, n, 3.0, r=np.full(n, 2.0))
        q0 = np.array([[0.5, -0.25, 1.0]])
        ref = shortest(q0, q1, 2.0)
        out = shortest(q0, q1, 2.0, simd=simd)
        np.testing.assert_allclose(out, ref, rtol=BOUND, atol=BOUND)


@pytest.mark.parametrize("simd", LEVELS)
def test_out_of_range_and_non_finite_inputs_are_the_scalar_kernel_s(simd):
    rng = np.random.default_rng(3)
    q0, q1, r = random_pairs(rng, 64, 3.0)
    q0[0, 2] = 2e5
    q1[1, 2] = -1e7
    q0[2, 0] = np.nan
    q1[3, 2] = np.inf
    r[4] = np.inf
    ref = shortest(q0, q1, r)
    out = shortest(q0, q1, r, simd=simd)
    np.testing.assert_array_equal(np.isnan(out), np.isnan(ref))
    ok = ~np.isnan(ref)
    np.testing.assert_allclose(out[ok], ref[ok], rtol=BOUND, atol=BOUND)
    np.testing.assert_array_equal(out[:5][ok[:5]], ref[:5][ok[:5]])  # those were scalar


@pytest.mark.parametrize("simd", LEVELS)
def test_threads_give_the_same_answers(simd):
    rng = np.random.default_rng(11)
    q0, q1, r = random_pairs(rng, 100_003, 3.0)
    np.testing.assert_array_equal(shortest(q0, q1, r, simd=simd, workers=2),
                                  shortest(q0, q1, r, simd=simd, workers=1))


def test_flagged_lanes_are_rare_on_ordinary_pairs():
    """The scalar fallback is for the edges: below 0.5% of random pairs with small headings."""
    rng = np.random.default_rng(13)
    q0, q1, r = random_pairs(rng, 200_000, 3.0)
    out = np.empty(len(q0))
    redone = np.empty(len(q0), dtype=np.uint8)
    for simd in LEVELS:
        core.shortest_redone(q0, q1, r, ALL, out, redone, simd)
        assert redone.mean() < 5e-3, simd


def test_unknown_or_unsupported_level_is_refused():
    q = np.zeros((1, 3))
    out = np.empty(1)
    with pytest.raises(ValueError):
        core.shortest(q, q, np.ones(1), ALL, out, 1, "avx1024")


@pytest.mark.slow
def test_environment_variable_forces_the_level():
    here = pathlib.Path(__file__).resolve()
    code = (f"import sys; sys.path.insert(0, {str(here.parent)!r}); "
            "import test_core_simd as t; print(t.core.simd_level())")
    for want in ["scalar", *LEVELS]:
        env = dict(os.environ, DUBTOUR_SIMD=want)
        done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, check=True)
        assert done.stdout.strip().splitlines()[-1] == want


# ---- the approximations' own bounds -------------------------------------------------------

LD = np.longdouble


@pytest.mark.slow
@pytest.mark.parametrize("simd", LEVELS)
def test_sincos_bound(simd):
    rng = np.random.default_rng(17)
    k = np.arange(-63_662, 63_663, dtype=float)
    h = np.concatenate([
        rng.uniform(-1e5, 1e5, 1_000_000), rng.uniform(-4.0, 4.0, 500_000),
        k * (np.pi / 2) + rng.uniform(-1e-9, 1e-9, k.size),  # near zeros of sin and cos
        k * (np.pi / 4), np.array([0.0, -0.0, 1e5, -1e5, np.pi / 4, -np.pi / 4])])
    out = np.empty_like(h)
    for fn, ref in (("sin", np.sin), ("cos", np.cos)):
        core.simd_math(fn, h, h, out, simd)
        err = np.abs(out.astype(LD) - ref(h.astype(LD)))
        assert float(err.max()) <= core.SIMD_SINCOS_ERR, (fn, float(err.max()))


@pytest.mark.slow
@pytest.mark.parametrize("simd", LEVELS)
def test_atan2_bound(simd):
    rng = np.random.default_rng(19)
    n = 1_000_000
    ang = rng.uniform(-np.pi, np.pi, n)
    mag = 10.0 ** rng.uniform(-12, 12, n)
    y = np.concatenate([np.sin(ang) * mag, rng.normal(size=n),
                        np.tan(np.pi / 8) * np.ones(1000) * 10.0 ** rng.uniform(-3, 3, 1000),
                        [0.0, 1.0, -1.0, 1.0, 1.0]])
    x = np.concatenate([np.cos(ang) * mag, rng.normal(size=n),
                        10.0 ** rng.uniform(-3, 3, 1000) * 0 + 1.0, [1.0, 0.0, 0.0, 1.0, -1.0]])
    out = np.empty_like(y)
    core.simd_math("atan2", y, x, out, simd)
    err = np.abs(out.astype(LD) - np.arctan2(y.astype(LD), x.astype(LD)))
    assert float(err.max()) <= core.SIMD_ATAN2_ERR, float(err.max())


@pytest.mark.parametrize("simd", LEVELS)
def test_acos_bound(simd):
    rng = np.random.default_rng(23)
    n = 500_000
    c = np.concatenate([rng.uniform(-1, 1, n), 1 - 10.0 ** rng.uniform(-17, 0, n),
                        -1 + 10.0 ** rng.uniform(-17, 0, n), [-1.0, 1.0, 0.0, -0.0, 0.5, -0.5]])
    out = np.empty_like(c)
    core.simd_math("acos", c, c, out, simd)
    err = np.abs(out.astype(LD) - np.arccos(c.astype(LD)))
    assert float(err.max()) <= core.SIMD_ACOS_ERR, float(err.max())
