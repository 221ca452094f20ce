// pair_words over the lanes of one instruction set: the body of the lanes kernel of
// dubtour/simd/tables.hpp, compiled once per instruction set (src/cpp/simd/tour_tables_*.cpp,
// without FMA outside the polynomials: the flags are in CMakeLists.txt). Only the kernel's
// constants are used from kernel.hpp: calling one of its inline functions here would compile a
// copy of it for this instruction set that the linker could pick for the baseline code. The
// transcendentals are the block kernel's polynomials (simd/math.hpp).
//
// Same per-ISA rules as vec.hpp: internal linkage only.
#pragma once

#include <cstring>
#include <limits>
#include <utility>

#include "dubtour/kernel.hpp"
#include "dubtour/simd/math.hpp"
#include "dubtour/simd/tables.hpp"

namespace dubtour {
namespace DUBTOUR_SIMD_ISA {
namespace {

V load(const double* p) {
    V v;
    std::memcpy(&v, p, sizeof(V));
    return v;
}

// kernel.hpp's mod2pi
V mod2pi(V x) {
    const V out = x - vfloor((x + kWrapSnap) * kInvTwoPi) * kTwoPi;
    return sel(out <= 0.0, splat(0.0), out);
}

// kernel.hpp's ccc_middle
V ccc_middle(V c) {
    const M absent = vabs(c) > 1.0 + kExistTol;
    V pc = vmin(vmax(c, splat(-1.0)), splat(1.0));
    pc = sel(pc < kTangentClamp - 1.0, splat(-1.0), pc);
    const V p = sel(pc >= 1.0, splat(0.0), kTwoPi - vacos(pc));
    return sel(absent, splat(kNaN), p);
}

struct Seg {
    V t, p, q;
};

// Lanes where an arc a of a present word (NaN: absent, never flagged) lies within m of a
// place where the solver's decisions change: 0 and a full turn (mod2pi's wrap and snap) and
// half a turn (the signature's bit).
M near_edge(V a, V m) {
    return (a < m) | (vabs(a - kPi) <= m) | (a > (kTwoPi - kWrapSnap) - m);
}

// Lanes of seg where the polynomials' error could put an arc on the other side of an edge.
M doubtful(const Seg& s, int w, V m) {
    M out = near_edge(s.t, m) | near_edge(s.q, m);
    if (w >= RLR) out |= vabs(s.p - kPi) <= m;
    return out;
}

// The masks of one stage of a transpose of kLanes rows (__builtin_shuffle's two-register
// indices: 0 .. kLanes - 1 the first row, kLanes .. the second): rows a and b exchange their
// blocks of blk lanes, a keeping its even blocks and taking b's, b its odd ones.
template <int blk, int... j>
constexpr M stage_low(std::integer_sequence<int, j...>) {
    return M{((j & blk) == 0 ? j : kLanes + j - blk)...};
}

template <int blk, int... j>
constexpr M stage_high(std::integer_sequence<int, j...>) {
    return M{((j & blk) == 0 ? j + blk : kLanes + j)...};
}

template <int blk>
void transpose_stage(V* row) {
    constexpr auto lanes = std::make_integer_sequence<int, kLanes>{};
    for (int i = 0; i < kLanes; ++i) {
        if (i & blk) continue;
        const V a = row[i], b = row[i + blk];
        row[i] = __builtin_shuffle(a, b, stage_low<blk>(lanes));
        row[i + blk] = __builtin_shuffle(a, b, stage_high<blk>(lanes));
    }
}

// A lane's table in one piece: its six words' (t, p, q) and its six margins, 24 doubles, where
// the margins follow the segments (the solver's knots: marg == tab + 18, the same stride).
// The 24 registers (one value of every lane each) transposed kLanes at a time, so that each
// lane's values go out in whole registers rather than one double at a time.
bool whole_rows(const simd::LaneTables& to) {
    return to.marg == to.tab + 3 * kWords && to.marg_stride == to.tab_stride;
}

void store_rows(const simd::LaneTables& to, const V (&value)[4 * kWords], std::size_t i0) {
    for (int first = 0; first < 4 * kWords; first += kLanes) {
        V row[kLanes];
        for (int c = 0; c < kLanes; ++c) row[c] = value[first + c];
        transpose_stage<1>(row);
        transpose_stage<2>(row);
        if constexpr (kLanes == 8) transpose_stage<4>(row);
        for (int k = 0; k < kLanes; ++k)
            std::memcpy(to.tab + (i0 + k) * to.tab_stride + first, &row[k], sizeof(V));
    }
}

void store(const simd::LaneTables& out, int w, const Seg& s, std::size_t lane0) {
    for (int k = 0; k < kLanes; ++k) {
        double* row = out.tab + (lane0 + k) * out.tab_stride + 3 * w;
        row[0] = s.t[k];
        row[1] = s.p[k];
        row[2] = s.q[k];
    }
}

// Each word's length r (t + p + q) (inf where absent) and the leg's signature bits, and if
// wanted its shortest word and the next shortest length, as the solver works them out from
// the tables (tour_solver.cpp, finish and rank_words; simd::LaneTables).
void summarise(const Seg* out, double r, const simd::LaneTables& to, std::size_t i0) {
    M sig = {};
    V lo = splat(kInf), next = splat(kInf), at = splat(0.0);
    for (int w = 0; w < kWords; ++w) {
        const Seg& g = out[w];
        const V v = (g.t + g.p + g.q) * r;
        const V len = sel(v == v, v, splat(kInf));
        for (int k = 0; k < kLanes; ++k) to.len[(i0 + k) * to.len_stride + w] = len[k];
        // rank_words' selects: std::min(next, len) is len < next ? len : next
        const M below = len < lo;
        next = sel(below, lo, vmin(len, next));
        at = sel(below, splat(w), at);
        lo = sel(below, len, lo);
        M b = ((g.t == g.t) & 1) | ((g.t > kPi) & 1) << 1;
        if (w < RLR)
            b |= ((g.q > kPi) & 1) << 2;
        else
            b |= ((g.p > kPi) & 1) << 2 | ((g.q > kPi) & 1) << 3;
        sig |= b << simd::kSignatureAt[w];
    }
    for (int k = 0; k < kLanes; ++k) to.sig[i0 + k] = static_cast<std::uint32_t>(sig[k]);
    if (!to.rank) return;
    for (int k = 0; k < kLanes; ++k) {
        to.rank[(i0 + k) * to.rank_stride] = static_cast<int>(at[k]);
        to.runner_up[(i0 + k) * to.runner_up_stride] = next[k];
    }
    if (!to.tie) return;
    // the solver's differs_by_more(next, lo), the same operations: a near tie where it fails
    constexpr double eps = std::numeric_limits<double>::epsilon();
    const M clear = next - lo > to.tie_margin + 8.0 * eps * (vabs(next) + vabs(lo));
    const M tie = (next < kInf) & ~clear;
    for (int k = 0; k < kLanes; ++k) to.tie[i0 + k] = tie[k] != 0;
}

void lanes(const simd::PairColumns& in, double r, unsigned bits, double arc_margin,
           const simd::LaneTables& to, std::size_t i0) {
    const V x0 = load(in.x0 + i0), y0 = load(in.y0 + i0), h0 = load(in.h0 + i0);
    const V c0 = load(in.c0 + i0), s0 = load(in.s0 + i0);
    const V x1 = load(in.x1 + i0), y1 = load(in.y1 + i0), h1 = load(in.h1 + i0);
    const V c1 = load(in.c1 + i0), s1 = load(in.s1 + i0);
    // frame()
    const V dx = x1 - x0, dy = y1 - y0;
    const V dist = vsqrt(dx * dx + dy * dy);
    const M apart = dist > 0.0;
    const V ux = sel(apart, dx / dist, splat(1.0)), uy = sel(apart, dy / dist, splat(0.0));
    const V d = dist / r;
    const V ca = c0 * ux + s0 * uy, sa = s0 * ux - c0 * uy;
    const V cb = c1 * ux + s1 * uy, sb = s1 * ux - c1 * uy;
    // straights()
    const V dm = sa - sb;
    const V y = cb - ca;
    const V tl = d + dm, tr = d - dm;
    const V pl = vsqrt(tl * tl + y * y), pr = vsqrt(tr * tr + y * y);
    // existence()
    const V cab = ca * cb + sa * sb;
    const V d2 = d * d;
    const V y2 = 2.0 * d * (sa + sb);
    const V mixed = d2 - 2.0 + 2.0 * cab;
    const V ccc = 6.0 - d2 + 2.0 * cab;
    const V x2 = 2.0 * d * (sa - sb);
    const V p2_lsr = mixed + y2, p2_rsl = mixed - y2;
    const V cos_rlr = (ccc + x2) * 0.125, cos_lrl = (ccc - x2) * 0.125;
    // margins_of()
    const V m_rlr = 1.0 - vabs(cos_rlr), m_lrl = 1.0 - vabs(cos_lrl);
    const V margins[kWords] = {splat(kInf), splat(kInf), p2_lsr, p2_rsl, m_rlr, m_lrl};
    const V nan = splat(kNaN);
    const Seg none{nan, nan, nan};
    auto has = [&](int w) { return (bits >> w) & 1u; };
    // same_side_direction(): h0 where the circles coincide
    auto side = [&](V tx, V ty, V p) {
        // (where tx = ty = 0 the circles coincide, and vatan2's NaN is not selected)
        const V theta = vatan2(tx * uy + ty * ux, tx * ux - ty * uy);
        return sel(p < kCoincide, h0, theta);
    };
    // ccc(): (t, p, q) from the middle arc p, NaN where absent
    auto ccc_word = [&](V p, V u, V ab) {
        const M absent = p != p;
        const V t = mod2pi(u + 0.5 * p);
        const V q = mod2pi(ab - t + p);
        return Seg{sel(absent, nan, t), p, sel(absent, nan, q)};
    };
    Seg out[kWords] = {none, none, none, none, none, none};
    if (has(LSL) || has(LRL)) {
        const V thl = side(tl, y, pl);
        if (has(LSL)) out[LSL] = Seg{mod2pi(1.0 * (thl - h0)), pl, mod2pi(-1.0 * (thl - h1))};
        if (has(LRL)) out[LRL] = ccc_word(ccc_middle(cos_lrl), thl - h0, h1 - h0);
    }
    if (has(RSR) || has(RLR)) {
        const V thr = side(tr, -y, pr);
        if (has(RSR)) out[RSR] = Seg{mod2pi(-1.0 * (thr - h0)), pr, mod2pi(1.0 * (thr - h1))};
        if (has(RLR)) out[RLR] = ccc_word(ccc_middle(cos_rlr), h0 - thr, h0 - h1);
    }
    // mixed_straight() and mixed_direction(), then csc(): NaN where absent
    M bad = {};  // lanes the solver must evaluate with the scalar kernel
    auto mixed_word = [&](V p2, double sign) {
        const M absent = p2 + kExistTol < 0.0;
        V pp = sel(p2 > 0.0, p2, splat(0.0));
        pp = sel(pp < kTangentClamp, splat(0.0), pp);
        const V p = vsqrt(pp);
        const V x = d + sign * (sa + sb);
        const V yy = -sign * (ca + cb);
        const V fx = x * p - sign * 2.0 * yy, fy = yy * p + sign * 2.0 * x;
        bad |= ~absent & (fx == 0.0) & (fy == 0.0);  // vatan2(0, 0) is NaN, atan2's is not
        const V theta = vatan2(fx * uy + fy * ux, fx * ux - fy * uy);
        const V t = mod2pi(sign * (theta - h0)), q = mod2pi(sign * (theta - h1));
        return Seg{sel(absent, nan, t), sel(absent, nan, p), sel(absent, nan, q)};
    };
    if (has(LSR)) out[LSR] = mixed_word(p2_lsr, 1.0);
    if (has(RSL)) out[RSL] = mixed_word(p2_rsl, -1.0);
    const V m = splat(arc_margin);
    for (int w = 0; w < kWords; ++w) bad |= doubtful(out[w], w, m);
    if (whole_rows(to)) {
        V value[4 * kWords];
        for (int w = 0; w < kWords; ++w) {
            value[3 * w] = out[w].t;
            value[3 * w + 1] = out[w].p;
            value[3 * w + 2] = out[w].q;
            value[3 * kWords + w] = margins[w];
        }
        store_rows(to, value, i0);
    } else {
        for (int w = 0; w < kWords; ++w) store(to, w, out[w], i0);
        for (int k = 0; k < kLanes; ++k)
            for (int w = 0; w < kWords; ++w)
                to.marg[(i0 + k) * to.marg_stride + w] = margins[w][k];
    }
    for (int k = 0; k < kLanes; ++k) to.doubt[i0 + k] = bad[k] != 0;
    if (to.len) summarise(out, r, to, i0);
}

static_assert(simd::kTableLanes % kLanes == 0, "lanes");

inline void pair_words_impl(const simd::PairColumns& in, double r, unsigned bits,
                            double arc_margin, const simd::LaneTables& out, std::size_t n) {
    for (std::size_t i = 0; i < n; i += kLanes) lanes(in, r, bits, arc_margin, out, i);
}

}  // namespace
}  // namespace DUBTOUR_SIMD_ISA
}  // namespace dubtour
