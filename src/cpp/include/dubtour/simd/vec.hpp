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

#include <immintrin.h>

#include <cstdint>

namespace dubtour {
namespace DUBTOUR_SIMD_ISA {
namespace {

// One register of doubles: the lane count is the instruction set's (a wider generic vector
// would be split by the compiler, but its selects and comparisons partly scalarised).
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
    std::int64_t r = 0;
    for (int i = 0; i < kLanes; ++i) r |= m[i];
    return r != 0;
}

inline V vsqrt(V x) {
#if defined(__AVX512F__)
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
#if defined(__AVX512F__)
    return (V)_mm512_mask_roundscale_pd((__m512d)x, 0xff, (__m512d)x,
                                        _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
#elif defined(__AVX__)
    return (V)_mm256_round_pd((__m256d)x, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
#else
    // SSE2 has no rounding instruction: below 2^52 in magnitude, adding and subtracting 2^52
    // (with x's sign) rounds to the nearest integer, which is lowered by one where above x.
    // From 2^52 on every double is an integer; NaN fails the comparison and is kept.
    const V big = splat(4503599627370496.0);
    const V m = xorsign(big, x);
    V t = (x + m) - m;
    t = sel(t > x, t - 1.0, t);
    return sel(vabs(x) < big, t, x);
#endif
}

// kLanes strided doubles: p[0], p[step], ... (step 0 broadcasts one value).
inline V load(const double* p, std::size_t step) {
    V out;
    for (int i = 0; i < kLanes; ++i) out[i] = p[static_cast<std::size_t>(i) * step];
    return out;
}

}  // namespace
}  // namespace DUBTOUR_SIMD_ISA
}  // namespace dubtour
