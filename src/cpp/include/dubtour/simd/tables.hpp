// pair_words (kernel.hpp) over lanes: the word tables and margins of many pairs at once, for
// the touring solver's grid of knots.
//
// The arithmetic (the frame, the straights, the existence quantities, mod2pi and every word's
// segments) is done on registers, operation for operation as pair_words does it, so the
// margins and which words exist are pair_words' bit for bit. The transcendentals are the block
// kernel's polynomials (simd/math.hpp: vatan2 within kAtan2Err, vacos within kAcosErr of the
// truth), so an arc (t, p or q) may be off pair_words' by a few units in the last place, and
// by more where the arithmetic around it rounds at a large heading: at most `arc_margin`, which
// the caller derives from the headings (tour_solver.cpp, arc_margin_of). Each lane also gets a
// flag, `doubt`, where that error could move an arc across a place where the solver's decisions
// change (0 and a full turn, where mod2pi wraps or snaps; half a turn, the signature's bit), or
// where a present word's angle is atan2(0, 0): the solver evaluates those headings again with
// the scalar kernel. Compiled for AVX2 and for AVX-512, without FMA outside the polynomials
// (src/cpp/simd/tour_tables_*.cpp, the body in tables_lanes.hpp); nothing here is inline, so
// no copy of it can be merged into the baseline code.
#pragma once

#include <cstddef>
#include <cstdint>

namespace dubtour::simd {

// n pairs in columns: start (x0, y0, h0 and its cos c0, sin s0), goal (x1, y1, h1, c1, s1).
struct PairColumns {
    const double *x0, *y0, *h0, *c0, *s0, *x1, *y1, *h1, *c1, *s1;
};

// The touring solver's signature of one leg's table (tour_solver.cpp, signature()): word w's
// bits start at kSignatureAt[w]: whether it exists, then each turning segment (t, q for CSC;
// t, p, q for CCC) past half a turn. The second leg's bits sit kSignatureLeg higher.
constexpr int kSignatureAt[6] = {0, 3, 6, 9, 12, 16};
constexpr int kSignatureWidth[6] = {3, 3, 3, 3, 4, 4};
constexpr int kSignatureLeg = 20;

// Where the lanes kernel puts pair i's results: its six words' segments (t, p, q) at
// tab + i * tab_stride, its six margins at marg + i * marg_stride, its flag at doubt[i]. What the
// solver's knots take besides, worked out on the registers (null: not wanted): every word's
// length r (t + p + q) at len + i * len_stride (inf where absent, as the solver sums it: the
// same bits), and the leg's signature at sig[i]; and, with len, where rank is not null, the
// leg's shortest word (the first of equals) at rank + i * rank_stride and the next shortest
// length at runner_up + i * runner_up_stride, as the solver ranks them; and, with rank, where
// tie is not null, tie[i] 1 where a runner-up is not further from the shortest than
// tie_margin and the rounding of both (the solver's differs_by_more fails: a near tie, which
// settle_lanes makes exact), else 0. The strides let the solver's knots, one struct a
// heading, be written in place; the dense layout is (n, 6, 3), (n, 6), (n, 6), (n,), (n,).
struct LaneTables {
    double* tab;
    double* marg;
    unsigned char* doubt;
    double* len = nullptr;
    std::uint32_t* sig = nullptr;
    std::size_t tab_stride = 18, marg_stride = 6, len_stride = 6;
    int* rank = nullptr;
    double* runner_up = nullptr;
    std::size_t rank_stride = 1, runner_up_stride = 1;
    unsigned char* tie = nullptr;
    double tie_margin = 0.0;
};

// n must be a multiple of this (the AVX-512 version's lanes; the AVX2 one's divide it).
constexpr std::size_t kTableLanes = 8;

// pair_words(start_i, goal_i, r, WordSet{bits}) of pairs [0, n) into out: each arc within
// arc_margin of pair_words', the margins the same bits, and doubt[i] 1 where pair i must be
// evaluated by pair_words instead (see above), else 0. Only where the CPU has AVX2 (AVX-512 F,
// DQ, VL for the second).
void pair_words_avx2(const PairColumns& in, double r, unsigned bits, double arc_margin,
                     const LaneTables& out, std::size_t n);
void pair_words_avx512(const PairColumns& in, double r, unsigned bits, double arc_margin,
                       const LaneTables& out, std::size_t n);
using PairWordsLanes = decltype(&pair_words_avx2);

// The lanes kernel for this CPU, chosen once (AVX-512, else AVX2; null without either, or with
// DUBTOUR_SIMD=baseline or scalar): the one the touring solver's grid and clear_heading use.
PairWordsLanes active_pair_words_lanes();

// The arc_margin the touring solver gives the lanes kernel for pairs with headings h0 and h1
// (the fixed ends' raw headings; the moving end's is in [0, 2 pi)): a bound of the kernel's
// error in an arc, or 0 where the solver does not use the kernel (tour_solver.cpp).
double lanes_arc_margin(double h0, double h1);

}  // namespace dubtour::simd
