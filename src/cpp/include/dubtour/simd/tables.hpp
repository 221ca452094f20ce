// pair_words (kernel.hpp) over lanes: the word tables and margins of many pairs at once, the
// same bits as the scalar kernel.
//
// The arithmetic (the frame, the straights, the existence quantities, mod2pi and every word's
// segments) is done on registers, operation for operation as pair_words does it; the
// transcendentals are libm's own atan2 and acos, called lane by lane (a polynomial would move
// the last bits, and the touring solver's event search depends on them). So the tables are
// bit for bit pair_words', and the solver uses them for its grid of knots. Compiled for AVX2
// without FMA (src/cpp/simd/tour_tables_avx2.cpp); nothing here is inline, so no copy of it
// can be merged into the baseline code.
#pragma once

#include <cstddef>

namespace dubtour::simd {

// n pairs in columns: start (x0, y0, h0 and its cos c0, sin s0), goal (x1, y1, h1, c1, s1).
struct PairColumns {
    const double *x0, *y0, *h0, *c0, *s0, *x1, *y1, *h1, *c1, *s1;
};

// Lanes of the AVX2 version: n must be a multiple of this.
constexpr std::size_t kTableLanes = 4;

// pair_words(start_i, goal_i, r, WordSet{bits}) of pairs [0, n): the segments into tab
// (n, 6, 3) and the margins into marg (n, 6). Only where the CPU has AVX2.
void pair_words_avx2(const PairColumns& in, double r, unsigned bits, double* tab, double* marg,
                     std::size_t n);

}  // namespace dubtour::simd
