// The block kernel compiled for avx512 (flags in CMakeLists.txt); see dubtour/simd/batch.hpp.
#define DUBTOUR_SIMD_ISA isa_avx512
#include "dubtour/simd/batch.hpp"
#include "dubtour/simd/block.hpp"

namespace dubtour::simd {

void shortest_blocks_avx512(const Rows& rows, unsigned bits, double* out, std::size_t blocks,
                           ScalarPair scalar, unsigned char* redone) {
    isa_avx512::shortest_blocks_impl(rows.q0, rows.s0, rows.q1, rows.s1, rows.r, rows.sr, bits,
                                      out, blocks, scalar, redone);
}

void math_avx512(int fn, const double* x, const double* y, double* out, std::size_t n) {
    isa_avx512::eval_many(fn, x, y, out, n);
}

}  // namespace dubtour::simd
