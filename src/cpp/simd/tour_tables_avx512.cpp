// The touring solver's lanes kernel (dubtour/simd/tables.hpp) compiled for AVX-512 without FMA
// outside the polynomials (flags in CMakeLists.txt); the body is dubtour/simd/tables_lanes.hpp.
#define DUBTOUR_SIMD_ISA isa_tables_avx512
#include "dubtour/simd/tables_lanes.hpp"

namespace dubtour::simd {

void pair_words_avx512(const PairColumns& in, double r, unsigned bits, double arc_margin,
                       const LaneTables& out, std::size_t n) {
    isa_tables_avx512::pair_words_impl(in, r, bits, arc_margin, out, n);
}

}  // namespace dubtour::simd
