// A register of doubles: the lanes of the block kernel (src/cpp/include/dubtour/simd/block.hpp).
//
// V is a GCC vector extension type of kLanes doubles (8 under AVX-512, 4 under AVX2, 2 under
// SSE2) and M its lane mask (kLanes int64, -1 true, 0 false):
// + - * / and comparisons act lane by lane, `m ? a : b` selects, and a scalar operand is
// broadcast. Each is one register of the instruction set the translation unit is compiled for.
// Only sqrt and floor need intrinsics (there is no generic vector builtin for them in GCC).
//
// This header is compiled once per instruction set, inside that translation unit's own
// namespace (DUBTOUR_SIMD_ISA) and an unnamed one: every function here has internal linkage, so
// the linker can never merge an AVX-512 copy into the baseline code (a one-definition-rule trap
// with inline functions compiled under different -m flags).
#pragma once

#ifndef DUBTOUR_SIMD_ISA
#error "include dubtour/simd/vec.hpp only from a per-ISA translation unit (kernel_batch_*.cpp)"
#endif

#if DUBTOUR_X86
#include <immintrin.h>
#endif

#include <cstdint>

namespace dubtour {
namespace DUBTOUR_SIMD_ISA {
namespace {

// One register of doubles: the lane count is the instruction set's (a wider generic vector
// would be split by the compiler, but its selects and comparisons partly scalarised).
// (Without DUBTOUR_X86, on targets other than x86-64, the baseline is generic vector code of
// two lanes: the compiler's own instructions for + - * / and selects, lane by lane sqrt.)
#if defined(__AVX512F__)
constexpr int kLanes = 8;
#elif defined(__AVX__)
constexpr int kLanes = 4;
#else
constexpr int kLanes = 2;
#endif
typedef double V __attribute__((vector_size(8 * kLanes)));
typedef std::int64_t M __attribute__((vector_size(8 * kLanes)));

inline V splat(double x) { return V{} + x; }

inline V sel(M m, V a, V b) { return m ? a : b; }

inline V vabs(V x) { return (V)((M)x & 0x7fffffffffffffffLL); }

// x with the sign bit of s flipped into it (copysign(x, s) for x >= 0).
inline V xorsign(V x, V s) { return (V)((M)x ^ ((M)s & (std::int64_t)0x8000000000000000ULL)); }

inline V vmin(V a, V b) { return a < b ? a : b; }
inline V vmax(V a, V b) { return a > b ? a : b; }

inline bool any(M m) {
#if !DUBTOUR_X86
    bool out = false;
    for (int k = 0; k < kLanes; ++k) out = out || m[k] != 0;
    return out;
#elif defined(__AVX512F__)
    return _mm512_test_epi64_mask((__m512i)m, (__m512i)m) != 0;
#elif defined(__AVX__)
    return _mm256_movemask_pd((__m256d)m) != 0;
#else
    return _mm_movemask_pd((__m128d)m) != 0;
#endif
}

inline V vsqrt(V x) {
#if !DUBTOUR_X86
    V out;
    for (int k = 0; k < kLanes; ++k) out[k] = __builtin_sqrt(x[k]);
    return out;
#elif defined(__AVX512F__)
    // the masked form with x as the pass-through: the plain one starts from
    // _mm512_undefined_pd(), which GCC 12 reports as maybe uninitialised
    return (V)_mm512_mask_sqrt_pd((__m512d)x, 0xff, (__m512d)x);
#elif defined(__AVX__)
    return (V)_mm256_sqrt_pd((__m256d)x);
#else
    return (V)_mm_sqrt_pd((__m128d)x);
#endif
}

// floor, exact for every double (NaN and infinities pass through).
inline V vfloor(V x) {
#if DUBTOUR_X86 && defined(__AVX512F__)
    return (V)_mm512_mask_roundscale_pd((__m512d)x, 0xff, (__m512d)x,
                                        _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
#elif DUBTOUR_X86 && defined(__AVX__)
    return (V)_mm256_round_pd((__m256d)x, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
#else
    // SSE2 (and the generic code) has no rounding instruction: below 2^52 in magnitude, adding and subtracting 2^52
    // (with x's sign) rounds to the nearest integer, which is lowered by one where above x.
    // From 2^52 on every double is an integer; NaN fails the comparison and is kept.
    const V big = splat(4503599627370496.0);
    const V m = xorsign(big, x);
    V t = (x + m) - m;
    t = sel(t > x, t - 1.0, t);
    return sel(vabs(x) < big, t, x);
#endif
}

// a * b + c, fused where the instruction set has FMA (used only inside the polynomials, whose
// error bounds hold either way; everything that must round as the scalar kernel does is
// compiled with -ffp-contract=off and written without it).
inline V fmadd(V a, V b, V c) {
#if DUBTOUR_X86 && defined(__AVX512F__)
    return (V)_mm512_fmadd_pd((__m512d)a, (__m512d)b, (__m512d)c);
#elif DUBTOUR_X86 && defined(__FMA__)
    return (V)_mm256_fmadd_pd((__m256d)a, (__m256d)b, (__m256d)c);
#else
    return a * b + c;
#endif
}

// A bound from above on 1 / x for 1e-30 < x < 1e30 (a relative error below 1e-3, at a
// fraction of a division's cost): for error estimates, never for results.
inline V recip_over(V x) {
#if !DUBTOUR_X86
    return 1.001 / x;
#elif defined(__AVX512F__)
    return 1.001 * (V)_mm512_mask_rcp14_pd((__m512d)x, 0xff, (__m512d)x);
#elif defined(__AVX__)
    return 1.001 * (V)_mm256_cvtps_pd(_mm_rcp_ps(_mm256_cvtpd_ps((__m256d)x)));
#else
    return 1.001 * (V)_mm_cvtps_pd(_mm_rcp_ps(_mm_cvtpd_ps((__m128d)x)));
#endif
}

// (x, y, h) of kLanes rows of three doubles from p: row i at p + 3 i (step 3, three
// contiguous loads and shuffles) or one row for every lane (step 0).
inline void load_rows(const double* p, std::size_t step, V& x, V& y, V& h) {
    if (step == 0) {
        x = splat(p[0]);
        y = splat(p[1]);
        h = splat(p[2]);
        return;
    }
    V a, b, c;
    __builtin_memcpy(&a, p, sizeof(V));
    __builtin_memcpy(&b, p + kLanes, sizeof(V));
    __builtin_memcpy(&c, p + 2 * kLanes, sizeof(V));
#if defined(__AVX512F__)
    const V tx = __builtin_shufflevector(a, b, 0, 3, 6, 9, 12, 15, 0, 0);
    const V ty = __builtin_shufflevector(a, b, 1, 4, 7, 10, 13, 0, 0, 0);
    const V th = __builtin_shufflevector(a, b, 2, 5, 8, 11, 14, 0, 0, 0);
    x = __builtin_shufflevector(tx, c, 0, 1, 2, 3, 4, 5, 10, 13);
    y = __builtin_shufflevector(ty, c, 0, 1, 2, 3, 4, 8, 11, 14);
    h = __builtin_shufflevector(th, c, 0, 1, 2, 3, 4, 9, 12, 15);
#elif defined(__AVX__)
    const V tx = __builtin_shufflevector(a, b, 0, 3, 6, 0);
    const V ty = __builtin_shufflevector(a, b, 1, 4, 7, 0);
    const V th = __builtin_shufflevector(a, b, 2, 5, 0, 0);
    x = __builtin_shufflevector(tx, c, 0, 1, 2, 5);
    y = __builtin_shufflevector(ty, c, 0, 1, 2, 6);
    h = __builtin_shufflevector(th, c, 0, 1, 4, 7);
#else
    x = __builtin_shufflevector(a, b, 0, 3);
    y = __builtin_shufflevector(a, c, 1, 2);
    h = __builtin_shufflevector(b, c, 0, 3);
#endif
}

// kLanes radii: r[0], r[step], ... (step 0 or 1).
inline V load_radii(const double* r, std::size_t step) {
    if (step == 0) return splat(r[0]);
    V out;
    __builtin_memcpy(&out, r, sizeof(V));
    return out;
}

}  // namespace
}  // namespace DUBTOUR_SIMD_ISA
}  // namespace dubtour
