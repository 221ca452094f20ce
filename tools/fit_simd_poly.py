"""Fit the polynomial coefficients of the SIMD kernel's sine, cosine and arctangent.

    python tools/fit_simd_poly.py            # coefficients (C++) and the measured errors

The block kernel (src/cpp/include/dubtour/simd/math.hpp) evaluates, in double precision and
without fused multiply-adds:

    sin r = r + (r w) S(w),         w = r^2,  |r| <= pi/4
    cos r = (1 - w/2) + w^2 C(w),   w = r^2,  |r| <= pi/4
    atan z = z + (z w) A(w),        w = z^2,  |z| <= tan(pi/8)

S, C and A are polynomials in w. Each is fitted here, offline, by interpolating the exact
remainder (sin r - r) / (r w), (cos r - 1 + w/2) / w^2, (atan z - z) / (z w) (from their
Taylor series, summed to convergence) at Chebyshev nodes of its w interval, in x87 extended
precision (numpy.longdouble, 64-bit significand),
then truncating the Chebyshev series before its first coefficient below 1e-17 (each term
enters the result multiplied by w <= 0.62, so the rest is below ~1e-19 relative) and
converting it to monomial coefficients, which are rounded to double. The script then
evaluates each approximation exactly as the C++ does (double Horner, no FMA) on 2^20 points
spread over its interval and reports the largest error against the long-double truth, in
units of the result's last place and absolutely. The C++ tests repeat that check through the
bindings against libm (tests/test_core_simd.py).

The three parts of pi/2 for the range reduction (Cody & Waite) are cut from 60 digits of pi in
exact rational arithmetic (reduction_constants).

No coefficient here is copied from anywhere: they come out of this script.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

LD = np.longdouble
PI = LD("3.14159265358979323846264338327950288")


def _series(w: np.ndarray, coeffs: list) -> np.ndarray:
    out = np.zeros_like(w)
    for c in reversed(coeffs):
        out = out * w + LD(c)
    return out


def rem_sin(w: np.ndarray) -> np.ndarray:
    """(sin r - r) / (r w) at w = r^2, from its Taylor series -1/3! + w/5! - ... (converged to
    long double: on w <= (pi/4)^2 the 24th term is below 1e-60)."""
    terms, f = [], LD(1)
    for k in range(1, 25):
        f *= LD((2 * k) * (2 * k + 1))
        terms.append((-1) ** k / f)
    return _series(w, terms)


def rem_cos(w: np.ndarray) -> np.ndarray:
    """(cos r - 1 + w/2) / w^2 at w = r^2: 1/4! - w/6! + ..."""
    terms, f = [], LD(2)
    for k in range(2, 26):
        f *= LD((2 * k - 1) * (2 * k))
        terms.append((-1) ** k / f)
    return _series(w, terms)


def rem_atan(w: np.ndarray) -> np.ndarray:
    """(atan z - z) / (z w) at w = z^2: -1/3 + w/5 - ... (on w <= 0.172 the 60th term is below
    1e-46)."""
    terms = [(-1) ** k / LD(2 * k + 1) for k in range(1, 61)]
    return _series(w, terms)


def chebyshev_fit(g, width: LD, nodes: int = 64, tail: float = 1e-17) -> list[float]:
    """Monomial coefficients (lowest first, rounded to double) of the truncated Chebyshev
    interpolant of g on [0, width]."""
    k = np.arange(nodes)
    theta = PI * (k.astype(LD) + LD(0.5)) / nodes
    s = np.cos(theta)
    vals = g(width / 2 * (1 + s))
    cheb = np.array([2 / LD(nodes) * np.sum(vals * np.cos(j * theta)) for j in range(nodes)])
    cheb[0] /= 2
    # stop before the first coefficient below the tail (the series decays geometrically until
    # it meets the long-double noise, ~1e-18, so later ones are noise)
    degree = next(j for j in range(nodes) if abs(cheb[j]) < tail) - 1
    cheb = cheb[: degree + 1]
    # Chebyshev series in s = 2 w / width - 1 -> monomials in s (T_{j+1} = 2 s T_j - T_{j-1})
    poly_s = np.zeros(degree + 1, dtype=LD)
    t_prev = np.zeros(degree + 1, dtype=LD)
    t_prev[0] = 1
    t_cur = np.zeros(degree + 1, dtype=LD)
    if degree >= 1:
        t_cur[1] = 1
    poly_s += cheb[0] * t_prev
    for j in range(1, degree + 1):
        poly_s += cheb[j] * t_cur
        nxt = np.zeros(degree + 1, dtype=LD)
        nxt[1:] = 2 * t_cur[:-1]
        nxt -= t_prev
        t_prev, t_cur = t_cur, nxt
    # substitute s = a w - 1 (Horner on polynomials)
    a = 2 / width
    out = np.zeros(degree + 1, dtype=LD)
    for c in reversed(poly_s):
        shifted = np.zeros(degree + 1, dtype=LD)
        shifted[1:] = a * out[:-1]
        shifted -= out
        shifted[0] += c
        out = shifted
    return [float(c) for c in out]


def horner(coeffs: list[float], w: np.ndarray) -> np.ndarray:
    out = np.full_like(w, coeffs[-1])
    for c in reversed(coeffs[:-1]):
        out = out * w + c
    return out


def ulp(x: np.ndarray) -> np.ndarray:
    return np.spacing(np.abs(x).astype(np.float64))


def check_sin_cos(S: list[float], C: list[float], n: int = 1 << 20) -> dict:
    r = np.linspace(0.0, float(PI / 4), n)
    w = r * r
    sin_d = r + (r * w) * horner(S, w)
    cos_d = (1.0 - 0.5 * w) + (w * w) * horner(C, w)
    rl = r.astype(LD)
    es = np.abs(sin_d.astype(LD) - np.sin(rl))
    ec = np.abs(cos_d.astype(LD) - np.cos(rl))
    return {"sin_ulp": float(np.max(es[1:] / ulp(np.sin(rl[1:])))), "sin_abs": float(es.max()),
            "cos_ulp": float(np.max(ec / ulp(np.cos(rl)))), "cos_abs": float(ec.max())}


def check_atan(A: list[float], top: float, n: int = 1 << 20) -> dict:
    z = np.linspace(0.0, top, n)
    w = z * z
    at = z + (z * w) * horner(A, w)
    ea = np.abs(at.astype(LD) - np.arctan(z.astype(LD)))
    return {"atan_ulp": float(np.max(ea[1:] / ulp(np.arctan(z[1:].astype(LD))))),
            "atan_abs": float(ea.max())}


def cpp(name: str, coeffs: list[float]) -> str:
    body = ",\n    ".join(f"{c!r}" for c in coeffs)
    return f"constexpr double {name}[{len(coeffs)}] = {{\n    {body}}};"


# pi to 60 digits, for the reduction constants (exact rational arithmetic below)
PI_DIGITS = Fraction("3.141592653589793238462643383279502884197169399375105820974944")


def _truncate(x: Fraction, bits: int) -> Fraction:
    """x > 0 cut to its leading `bits` significant bits."""
    e = math.floor(math.log2(x))
    scale = Fraction(2) ** (bits - 1 - e)
    return Fraction(math.floor(x * scale)) / scale


def reduction_constants(bits: int = 33) -> tuple[float, float, float, float]:
    """pi/2 as P1 + P2 + P3 (Cody & Waite): P1 and P2 of `bits` significant bits each, so that
    k P1 and k P2 are exact in double for |k| < 2^(53 - bits), P3 the rest rounded; and the
    remainder pi/2 - (P1 + P2 + P3)."""
    half = PI_DIGITS / 2
    p1 = _truncate(half, bits)
    p2 = _truncate(half - p1, bits)
    p3 = float(half - p1 - p2)
    return float(p1), float(p2), p3, float(half - p1 - p2 - Fraction(p3))


def main() -> None:
    quarter = PI / 4
    tan8 = np.tan(PI / 8)
    S = chebyshev_fit(rem_sin, quarter * quarter)
    C = chebyshev_fit(rem_cos, quarter * quarter)
    # a hair past tan(pi/8): the reduction's z = (y - x) / (x + y) rounds
    A = chebyshev_fit(rem_atan, (tan8 * LD(1.0001)) ** 2)
    print("// fitted by tools/fit_simd_poly.py (Chebyshev interpolation in long double)")
    print("// S(w), sin r = r + r w S(w); lowest degree first")
    print(cpp("kSin", S))
    print("// C(w), cos r = 1 - w / 2 + w^2 C(w)")
    print(cpp("kCos", C))
    print("// A(w), atan z = z + z w A(w)")
    print(cpp("kAtan", A))
    p1, p2, p3, rest = reduction_constants()
    print(f"// pi/2 = P1 + P2 + P3 (+ {rest:.1e}); P1, P2 of 33 bits")
    print(f"constexpr double kPio2_1 = {p1.hex()};")
    print(f"constexpr double kPio2_2 = {p2.hex()};")
    print(f"constexpr double kPio2_3 = {p3.hex()};")
    print()
    print("measured:", check_sin_cos(S, C), check_atan(A, float(tan8 * LD(1.0001))))


if __name__ == "__main__":
    main()
