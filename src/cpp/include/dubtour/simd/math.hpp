// Sine, cosine, arctangent and arc cosine of eight lanes: the block kernel's transcendentals.
//
// Polynomials fitted for dubtour by tools/fit_simd_poly.py (Chebyshev interpolation of the
// exact remainders in long double, rounded to double; run it to see the coefficients and the
// errors below come out again). Evaluated by Horner in double, with fused multiply-adds where
// the instruction set has them (AVX2, AVX-512: the bounds below hold for both; the tests check
// every level).
//
// Error bounds, measured by the script on 2^20 points of each reduced interval against
// long-double truth, and tested through the bindings against libm (tests/test_core_simd.py):
//   sin r, |r| <= pi/4 ... 0.73 ulp         cos r ... 1.24 ulp (1.4e-16 absolute)
//   atan z, |z| <= tan(pi/8) ... 0.63 ulp
// and for the whole functions, on their full ranges (the reduction adds its own rounding):
//   vsincos(h), |h| <= 1e5 .... |error| <= kSinCosErr absolute
//   vatan2(y, x) .............. |error| <= kAtan2Err absolute (the octant steps round once more)
//   vacos(c), |c| <= 1 ........ |error| <= kAcosErr (atan2(sqrt((1-c)(1+c)), c))
// (the bounds are in bounds.hpp, where the bindings read them for the tests).
//
// Same per-ISA rules as vec.hpp: internal linkage only.
#pragma once

#include <cstddef>

#include "dubtour/simd/bounds.hpp"
#include "dubtour/simd/vec.hpp"

namespace dubtour {
namespace DUBTOUR_SIMD_ISA {
namespace {

// Absolute error bounds of the whole functions (what the block kernel's error analysis uses).
using simd::kAcosErr;
using simd::kAtan2Err;
using simd::kSinCosErr;

namespace coef {
// fitted by tools/fit_simd_poly.py (Chebyshev interpolation in long double)
// S(w), sin r = r + r w S(w); lowest degree first
constexpr double kSin[7] = {
    -0.16666666666666666,    0.008333333333333331,   -0.0001984126984126531,
    2.7557319219209563e-06,  -2.5052106146039183e-08, 1.6058515475843737e-10,
    -7.5857024463182e-13};
// C(w), cos r = 1 - w / 2 + w^2 C(w)
constexpr double kCos[6] = {
    0.041666666666666664,  -0.00138888888888874,     2.4801587298767915e-05,
    -2.755731727245018e-07, 2.0876146369357987e-09, -1.1382637562353758e-11};
// A(w), atan z = z + z w A(w)
constexpr double kAtan[12] = {
    -0.3333333333333333,  0.19999999999999823,  -0.14285714285663378, 0.1111111110542571,
    -0.09090908764550149, 0.0769229664711612,   -0.06666429160453524, 0.05878972872260003,
    -0.05230747268013502, 0.04552820012787152,  -0.03459980620542891, 0.01631603464126923};

// pi/2 in three parts (Cody & Waite): the first two of 33 significant bits, so that k times
// either is exact for |k| < 2^20 (|h| <= 1e5 gives |k| <= 63662), the third the rest rounded;
// pi/2 - (P1 + P2 + P3) ~ 1e-37. From tools/fit_simd_poly.py (exact rational arithmetic).
constexpr double kPio2_1 = 0x1.921fb544p+0;
constexpr double kPio2_2 = 0x1.0b4611a6p-34;
constexpr double kPio2_3 = 0x1.3198a2e037073p-69;
constexpr double kTwoOverPi = 0.6366197723675814;
constexpr double kPi = 3.141592653589793;
constexpr double kHalfPi = 1.5707963267948966;
constexpr double kQuarterPi = 0.7853981633974483;
constexpr double kTanEighthPi = 0.41421356237309503;
}  // namespace coef

template <int N>
inline V horner(const double (&c)[N], V w) {
    V out = splat(c[N - 1]);
    for (int i = N - 2; i >= 0; --i) out = fmadd(out, w, splat(c[i]));
    return out;
}

// sin and cos of h for |h| <= 1e5 (beyond that the reduction loses accuracy; callers check).
inline void vsincos(V h, V& s, V& c) {
    using namespace coef;
    const V k = vfloor(h * kTwoOverPi + 0.5);
    const V r = ((h - k * kPio2_1) - k * kPio2_2) - k * kPio2_3;
    const V w = r * r;
    const V sr = r + (r * w) * horner(kSin, w);
    const V cr = (1.0 - 0.5 * w) + (w * w) * horner(kCos, w);
    // quadrant q = k mod 4 (exact, as a double): (sin, cos) h = (sr, cr), (cr, -sr), (-sr, -cr),
    // (-cr, sr)
    const V q = k - 4.0 * vfloor(k * 0.25);
    const M odd = (q == 1.0) | (q == 3.0);
    const V sv = sel(odd, cr, sr), cv = sel(odd, sr, cr);
    const M neg_s = q >= 2.0, neg_c = (q == 1.0) | (q == 2.0);
    s = sel(neg_s, -sv, sv);
    c = sel(neg_c, -cv, cv);
}

// atan2(y, x) for (x, y) != (0, 0): the octant by comparisons, atan on [0, tan(pi/8)] directly
// and above it as pi/4 + atan((a - b) / (a + b)).
inline V vatan2(V y, V x) {
    using namespace coef;
    const V ax = vabs(x), ay = vabs(y);
    const V big = vmax(ax, ay), small = vmin(ax, ay);
    const M upper = small > kTanEighthPi * big;
    const V z = sel(upper, small - big, small) / sel(upper, small + big, big);
    const V w = z * z;
    V a = z + (z * w) * horner(kAtan, w);
    a = sel(upper, kQuarterPi + a, a);
    a = sel(ay > ax, kHalfPi - a, a);
    a = sel(x < 0.0, kPi - a, a);
    return xorsign(a, y);
}

// acos(c) for c in [-1, 1], as atan2(sqrt((1 - c)(1 + c)), c): near +-1 one factor is exact
// and the root has a relative error of about an ulp, so there is no cancellation.
inline V vacos(V c) { return vatan2(vsqrt((1.0 - c) * (1.0 + c)), c); }

// The functions above over arrays, for the tests of their bounds: fn 0 sin, 1 cos, 2 atan2(y,
// x), 3 acos(x). The last partial register is padded with copies of the first element.
inline void eval_many(int fn, const double* x, const double* y, double* out, std::size_t n) {
    for (std::size_t i = 0; i < n; i += kLanes) {
        V a, b;
        for (int k = 0; k < kLanes; ++k) {
            const std::size_t j = i + static_cast<std::size_t>(k) < n ? i + k : 0;
            a[k] = x[j];
            b[k] = y ? y[j] : 0.0;
        }
        V s, c;
        switch (fn) {
            case 0: vsincos(a, s, c); break;
            case 1: vsincos(a, c, s); break;
            case 2: s = vatan2(a, b); break;
            default: s = vacos(a); break;
        }
        for (int k = 0; k < kLanes && i + static_cast<std::size_t>(k) < n; ++k) out[i + k] = s[k];
    }
}

}  // namespace
}  // namespace DUBTOUR_SIMD_ISA
}  // namespace dubtour
