// The batch shortest length of a register of pairs at once: pair_shortest (kernel.hpp) over
// lanes.
//
// Every word is solved in every lane, without branches (a word's absence is a select, not an
// early return; only a word absent from every lane of a register is skipped), with the same
// arithmetic as the scalar kernel, operation for operation: the frame, the straights, the
// existence quantities, mod2pi, the word sums and their minimum. Only the transcendentals
// differ: sincos, atan2 and acos are the polynomials of math.hpp instead of libm, so a lane's
// cosines and angles are off the scalar kernel's by a few units in the last place. Away from
// the kernel's discontinuities that moves a length by far less than the budget; at a
// discontinuity it could change the answer's kind (a word existing or not, an arc of 0 or of a
// full turn, a straight clamped or not). So each lane also carries a mask, `redo`, of every
// place where the inputs' error could reach across one, or push the length past the budget,
// and the driver recomputes those lanes with the scalar kernel: the answers are the scalar
// kernel's in kind, and within the budget of it in value.
//
// The budget, per lane: kBudget (1 / r + L) radii, so that the scaled length r L is within
// 1e-12 (1 + r L) of the scalar kernel's (the tests' bound) with a margin of four.
//
// The error bookkeeping (e = 2^-52; all bounds absolute, in radii or radians):
//   ca, sa, cb, sb ......... kTrigErr: sincos (kSinCosErr) against libm (half an ulp) through a
//                            rotation by (ux, uy), plus a different rounding of each product
//   tl, y and their p ...... eps_side = 4 kTrigErr + 4 e (d + 2)
//   LSL/RSR direction ...... eps_side / p + 6 e + kAtan2Err (a vector of length p turned by its
//                            error); none where the circles coincide (theta is h0 there)
//   p^2 of LSR/RSL ......... eps_p2 = (8 + 4 d) kTrigErr + 4 e ((d + 2)^2 + 1)
//   LSR/RSL straight ....... dp = eps_p2 / p (p = sqrt(p^2)); its direction 2 kTrigErr + 8 e +
//                            kAtan2Err + dp / 2 (the direction vector (x p - 2y, y p + 2x) has
//                            length >= 4)
//   CCC cosine c ........... eps_c = eps_p2 / 8; the middle arc moves by eps_c sqrt(2 / m) with
//                            m = 1 - |c| (acos' slope is 1 / sqrt(1 - c^2) <= 1 / sqrt(m)),
//                            at most kTau / 2 outside the zone below
//   a word's length ........ Word::dlen: the straight's error (theta cancels from t + q of
//                            LSL/RSR, and from the CCC sum ab + 2p; LSR/RSL's t and q follow p
//                            so that the sum moves by p^2 / (4 + p^2) dp), plus a rounding of
//                            each turn and of the sum; with large headings t and q may instead
//                            be frozen by the rounding of theta - h, which leaves dp in full
// and the answer's kind is kept by flagging, per lane:
//   - headings beyond 1e5 rad, a radius outside (1e-30, 1e30), d not below 1e30: scalar;
//   - LSL/RSR: p within eps_side of kCoincide (the direction switches to h0 there);
//   - LSR/RSL: p^2 within eps_p2 of -kExistTol (existence) or of kTangentClamp (the clamp);
//   - RLR/LRL, in the zone m in [-kExistTol - 2 eps_c, 8 (eps_c / kTau)^2 + 2 eps_c], where the
//     word may appear or vanish or its middle arc move by more than kTau / 2: always when
//     c >= 0 (a middle arc of a full turn snaps to 0 and moves t and q by pi each), else where
//     the word's length could be the shortest;
//   - every mod2pi whose input lies within its error (plus kWrapPad) of the wrap, where a turn
//     more or less (of t and of q: two) could make or unmake the shortest word;
//   - with headings above kSmallHeading rad (blocks with such a lane take the checked path):
//     every sum of a heading and an inexact angle whose exact value lies within the angle's
//     error of a rounding boundary, when that rounding is worth more than kFlipUlp
//     (ulp(1e5) = 1.5e-11); smaller roundings are in dlen;
//   - a word that could be the shortest whose dlen exceeds the budget.
// tests/test_core_simd.py checks the result on >= 10^6 pairs, adversarial ones included.
//
// Same per-ISA rules as vec.hpp: internal linkage only; from kernel.hpp only its constants.
#pragma once

#include <cstddef>
#include <cstdint>

#include "dubtour/kernel.hpp"
#include "dubtour/simd/math.hpp"

namespace dubtour {
namespace DUBTOUR_SIMD_ISA {
namespace {

constexpr double kE = 2.220446049250313e-16;  // 2^-52
constexpr double kTrigErr = 5.0 * kE;
// The zone of a CCC middle arc is where its error could exceed kTau / 2 (CCC lengths are at
// least pi, so this is within every lane's budget).
constexpr double kTau = 2.5e-13;
constexpr double kWrapPad = 1e-13;
// The most a lane's normalised length may differ from the scalar kernel's is
// kBudget (1 / r + L): the tests' 1e-12 (1 + r L) on the scaled length, with a margin of four.
constexpr double kBudget = 2.5e-13;
using simd::kHeadingMax;
constexpr double kSmallHeading = 64.0;
constexpr double kFlipUlp = 3e-14;

// Where a remainder of mod2pi is clear of the wrap for an input error delta (plus kWrapPad):
// between lo and hi (worked out once for the turns that share an error).
struct WrapPad {
    V lo, hi;
    explicit WrapPad(V delta)
        : lo(delta + (kWrapPad - kWrapSnap)), hi(((kTwoPi - kWrapSnap) - kWrapPad) - delta) {}
};

// The scalar kernel's mod2pi, and into flag the lanes where an input within the pad's delta of
// x could wrap the other way (the raw remainder near -kWrapSnap or 2 pi - kWrapSnap).
inline V mod2pi(V x, const WrapPad& pad, M& flag) {
    const V raw = x - vfloor((x + kWrapSnap) * kInvTwoPi) * kTwoPi;
    flag |= (raw < pad.lo) | (raw > pad.hi);
    return sel(raw < 0.0, splat(0.0), raw);
}

// a + b, and into flag the lanes where changing b by up to delta could round the sum to a
// different double, when that double is more than kFlipUlp away (Knuth's TwoSum gives the
// exact rounding error of the sum; the sum keeps its value while the exact one stays inside
// its rounding interval, which is narrower below a power of two).
inline V add_checked(V a, V b, V delta, M& flag) {
    const V s = a + b;
    const V bb = s - a;
    const V err = (a - (s - bb)) + (b - bb);
    const M bits = (M)s;
    const V ulp = (V)(bits & 0x7ff0000000000000LL) * kE;
    const M pow2 = vabs(s) == ulp * 4503599627370496.0;
    const V below = sel(pow2, 0.5 * ulp, ulp);
    flag |= (ulp > kFlipUlp) & ((err + delta >= 0.5 * ulp) | (err - delta <= -0.5 * below));
    return s;
}

template <bool kChecked>
inline V add(V a, V b, V delta, M& flag) {
    if constexpr (kChecked) {
        return add_checked(a, b, delta, flag);
    } else {
        (void)delta;
        (void)flag;
        return a + b;
    }
}

// kLanes pairs: start (x0, y0, h0), goal (x1, y1, h1), radius r.
struct Lanes {
    V x0, y0, h0, x1, y1, h1, r;
};

// One side's shared straight: LSL's (left) or RSR's (right) length p, direction theta, its
// error, and theta - h0 (LSL's t and LRL's u before wrapping; RSR's and RLR's up to sign).
struct Side {
    V p, theta, dtheta, rel0;
    M flips;  // where theta - h0 could round differently (add_checked)
};

// One word's normalised length (inf where absent or excluded), the length its flags are
// judged by (cand: as if it existed, where its existence is uncertain), and its flags: near,
// where the scalar length could differ by up to reach; wrap, by up to a full turn more or less.
// dlen bounds how far an unflagged len may be from the scalar kernel's.
struct Word {
    V len = V{} + kInf, cand = V{} + kInf, reach = V{} + 1e-10, dlen{};
    M near{}, wrap{};
};

// What one different rounding of a sum x costs where it is not checked: e |x| >= ulp(x). In
// the checked path, sums whose ulp exceeds kFlipUlp are flagged instead (add_checked); e |x| / 2
// < ulp(x), so where that exceeds kFlipUlp the sum was checked.
template <bool kChecked>
inline V flip_cost(V x) {
    const V ax = vabs(x);
    if constexpr (kChecked) return sel(0.5 * kE * ax > kFlipUlp, splat(0.0), kE * ax);
    return kE * ax;
}

// The middle arc of RLR or LRL from its cosine, as ccc_middle, with its error dp and flags.
struct Middle {
    V p, dp;
    M exists, zone;
};

inline Middle middle_arc(V c, V eps_c, V zone_hi, V near) {
    const V m = 1.0 - vabs(c);
    Middle out;
    out.exists = ~(vabs(c) > 1.0 + kExistTol);
    out.zone = (m >= -kExistTol - 2.0 * eps_c) & (m <= zone_hi);
    V pc = vmin(vmax(c, splat(-1.0)), splat(1.0));
    pc = sel(pc < kTangentClamp - 1.0, splat(-1.0), pc);
    out.p = sel(pc >= 1.0, splat(0.0), kTwoPi - vacos(pc));
    // outside the zone the middle arc moves by at most eps_c sqrt(2 / m) <= kTau / 2 (zone_hi
    // is where that bound reaches kTau / 2); in the zone (near -1: the length is continuous
    // there) acos moves by at most ~sqrt(2 dc), `near`
    out.dp = sel(out.zone, near, splat(0.5 * kTau)) + (kAtan2Err + 2.0 * kE * kPi);
    return out;
}

// The normalised shortest length over the allowed words (bits, Word order) of kLanes pairs,
// and into redo the lanes the scalar kernel must recompute.
template <bool kChecked>
inline V shortest_lanes(const Lanes& in, unsigned bits, M& redo) {
    V s0, c0, s1, c1;
    vsincos(in.h0, s0, c0);
    vsincos(in.h1, s1, c1);
    const V h0 = in.h0, h1 = in.h1;

    // the frame (kernel.hpp frame())
    const V dx = in.x1 - in.x0, dy = in.y1 - in.y0;
    const V dist = vsqrt(dx * dx + dy * dy);
    const M apart = dist > 0.0;
    const V ux = sel(apart, dx / dist, splat(1.0)), uy = sel(apart, dy / dist, splat(0.0));
    const V d = dist / in.r;
    const V ca = c0 * ux + s0 * uy, sa = s0 * ux - c0 * uy;
    const V cb = c1 * ux + s1 * uy, sb = s1 * ux - c1 * uy;
    redo |= ~((vabs(h0) <= kHeadingMax) & (vabs(h1) <= kHeadingMax) & (in.r > 0.0) &
              (in.r > 1e-30) & (in.r < 1e30) & (d < 1e30));

    // straights() and existence()
    const V dm = sa - sb, y = cb - ca;
    const V tl = d + dm, tr = d - dm;
    const V cab = ca * cb + sa * sb;
    const V d2 = d * d;
    const V y2 = 2.0 * d * (sa + sb);
    const V mixed = d2 - 2.0 + 2.0 * cab;
    const V ccc = 6.0 - d2 + 2.0 * cab;
    const V x2 = 2.0 * d * (sa - sb);

    const V eps_side = 4.0 * kTrigErr + 4.0 * kE * (d + 2.0);
    const V eps_p2 = (8.0 + 4.0 * d) * kTrigErr + 4.0 * kE * ((d + 2.0) * (d + 2.0) + 1.0);
    const V eps_c = 0.125 * eps_p2;

    const bool left = bits & ((1u << LSL) | (1u << LRL));
    const bool right = bits & ((1u << RSR) | (1u << RLR));
    // same_side_direction(): (tx, ty) = (tl, y) left, (tr, -y) right
    auto side = [&](V tx, V ty) {
        Side s;
        s.p = vsqrt(tx * tx + ty * ty);
        const M coincide = s.p < kCoincide;
        redo |= vabs(s.p - kCoincide) <= eps_side;
        s.theta = sel(coincide, h0, vatan2(tx * uy + ty * ux, tx * ux - ty * uy));
        s.dtheta = sel(coincide, splat(0.0), eps_side * recip_over(s.p) + 6.0 * kE + kAtan2Err);
        s.flips = M{};
        s.rel0 = add<kChecked>(s.theta, -h0, s.dtheta, s.flips);
        return s;
    };
    Side sl{}, sr{};
    if (left) sl = side(tl, y);
    if (right) sr = side(tr, -y);

    Word word[kWords];
    // csc(): t = mod2pi(sign_t (theta - h0)), q = mod2pi(sign_q (theta - h1))
    auto csc = [&](const Side& sd, double sign_t, double sign_q) {
        Word w;
        w.near = sd.flips;
        const WrapPad pad(sd.dtheta);
        const V t = mod2pi(sign_t * sd.rel0, pad, w.wrap);
        const V q_arg = add<kChecked>(sd.theta, -h1, sd.dtheta, w.near);
        const V q = mod2pi(sign_q * q_arg, pad, w.wrap);
        w.len = w.cand = (t + sd.p) + q;
        // theta cancels from t + q (or both are frozen by a large heading's rounding): the
        // straight's error, a rounding of each turn, of the sum
        w.dlen = eps_side + 2.0 * (flip_cost<kChecked>(sd.rel0) + flip_cost<kChecked>(q_arg)) +
                 4.0 * kE * w.len;
        return w;
    };
    if (bits & (1u << LSL)) word[LSL] = csc(sl, 1.0, -1.0);
    if (bits & (1u << RSR)) word[RSR] = csc(sr, -1.0, 1.0);
    // LSR (sign +1) and RSL (sign -1): mixed_straight() and mixed_direction()
    auto mixed_word = [&](V p2, double sign) {
        Word w;
        redo |= (vabs(p2 + kExistTol) <= eps_p2) | (vabs(p2 - kTangentClamp) <= eps_p2);
        const M exists = ~(p2 + kExistTol < 0.0);
        V pp = sel(p2 > 0.0, p2, splat(0.0));
        pp = sel(pp < kTangentClamp, splat(0.0), pp);
        const V p = vsqrt(pp);
        const V x = d + sign * (sa + sb);
        const V yy = -sign * (ca + cb);
        const V fx = x * p - sign * 2.0 * yy, fy = yy * p + sign * 2.0 * x;
        const V theta = vatan2(fx * uy + fy * ux, fx * ux - fy * uy);
        const V dp = sel(p > 0.0, eps_p2 * recip_over(p), splat(0.0));
        const V dtheta = 2.0 * kTrigErr + 8.0 * kE + kAtan2Err + 0.5 * dp;
        const V t_arg = add<kChecked>(theta, -h0, dtheta, w.near);
        const V q_arg = add<kChecked>(theta, -h1, dtheta, w.near);
        const WrapPad pad(dtheta);
        const V t = mod2pi(sign * t_arg, pad, w.wrap);
        const V q = mod2pi(sign * q_arg, pad, w.wrap);
        w.len = w.cand = sel(exists, (t + p) + q, splat(kInf));
        // t and q follow theta, which follows p so that the length moves by only
        // p^2 / (4 + p^2) dp; but a large heading's rounding may freeze t and q: dp in full
        const V follow = kChecked ? dp : (p * p) * recip_over(4.0 + p * p) * dp;
        w.dlen = follow + 2.0 * (dtheta - 0.5 * dp) +
                 2.0 * (flip_cost<kChecked>(t_arg) + flip_cost<kChecked>(q_arg)) +
                 4.0 * kE * (t + p + q);
        return w;
    };
    // A word absent from every lane, by more than its error, is skipped (inf, no flags): far
    // pairs rarely have CCC words, and a block's worth of pairs often lacks LSR or RSL.
    const V p2_lsr = mixed + y2, p2_rsl = mixed - y2;
    auto some_mixed = [&](V p2) { return any(~(p2 + kExistTol < -eps_p2)); };
    if ((bits & (1u << LSR)) && some_mixed(p2_lsr)) word[LSR] = mixed_word(p2_lsr, 1.0);
    if ((bits & (1u << RSL)) && some_mixed(p2_rsl)) word[RSL] = mixed_word(p2_rsl, -1.0);
    // RLR and LRL: ccc() from the middle arc, u the same side's theta - h0 up to sign
    const V zone_hi = 8.0 * (eps_c / kTau) * (eps_c / kTau) + 2.0 * eps_c;
    const V near = 1.5 * vsqrt(2.0 * eps_c);
    auto ccc_word = [&](V c, const Side& sd, V u, V ab) {
        Word w;
        w.near = sd.flips;
        const Middle mid = middle_arc(c, eps_c, zone_hi, near);
        const V dt = sd.dtheta + 0.5 * mid.dp;
        const V t_arg = add<kChecked>(u, 0.5 * mid.p, dt, w.near);
        const V t = mod2pi(t_arg, WrapPad(dt), w.wrap);
        const V a1 = add<kChecked>(ab, -t, dt, w.near);
        const V q_arg = add<kChecked>(a1, mid.p, dt + mid.dp, w.near);
        const V q = mod2pi(q_arg, WrapPad(dt + mid.dp), w.wrap);
        const V length = (t + mid.p) + q;
        // u cancels (the length is ab + 2 p up to wraps) or t and q are frozen: 2 dp at most
        w.dlen = 2.0 * mid.dp +
                 2.0 * (flip_cost<kChecked>(t_arg) + flip_cost<kChecked>(a1) +
                        flip_cost<kChecked>(q_arg)) +
                 4.0 * kE * length;
        w.reach = w.reach + 2.0 * mid.dp;
        // the zone, where the word may appear or vanish or its length move: near a middle arc
        // of pi (c < 0) the length is continuous, near a full turn (c > 0) it may snap to 0
        // (a full turn snapped to 0 moves t and q by pi each: always redone)
        w.near |= mid.zone & (c < 0.0);
        redo |= mid.zone & (c >= 0.0);
        w.len = sel(mid.exists, length, splat(kInf));
        w.cand = sel(mid.zone, length, w.len);
        return w;
    };
    const V c_rlr = (ccc + x2) * 0.125, c_lrl = (ccc - x2) * 0.125;
    auto some_ccc = [&](V c) { return any(~(vabs(c) > 1.0 + kExistTol + 2.0 * eps_c)); };
    if ((bits & (1u << RLR)) && some_ccc(c_rlr))
        word[RLR] = ccc_word(c_rlr, sr, -sr.rel0, h0 - h1);
    if ((bits & (1u << LRL)) && some_ccc(c_lrl)) word[LRL] = ccc_word(c_lrl, sl, sl.rel0, h1 - h0);

    V best = splat(kInf);
    for (int i = 0; i < kWords; ++i) best = vmin(best, word[i].len);
    // the budget: the tests' bound 1e-12 (1 + L) on the scaled length, with a margin of four
    const V tol = kBudget * (recip_over(in.r) * (1.0 - 2e-3) + best);
    // A word's flags matter only where it could be (or stop being) the shortest: a rounding
    // or a middle arc near pi moves its length by less than its reach, a wrap by a full turn
    // (both t and q at once: two).
    for (int i = 0; i < kWords; ++i) {
        if (!(bits & (1u << i))) continue;
        const Word& w = word[i];
        const M relevant = w.cand - w.reach <= best;
        redo |= relevant & (w.dlen > tol);
        redo |= (w.near & relevant) |
                (w.wrap & (w.cand - (2.0 * kTwoPi + w.reach) <= best));
    }
    return best;
}

// Scalar recomputation of one pair (the driver's pair_shortest, compiled for the baseline).
using ScalarPair = double (*)(const double* q0, const double* q1, double r, unsigned bits);

// Shortest lengths of pairs [0, 8 blocks) (one block of 8 is 8 / kLanes registers) of strided rows (q0 + i s0, q1 + i s1: x, y, h;
// r + i sr), written to out; lanes the block flags are recomputed by scalar (and marked in
// redone, when given).
inline void shortest_blocks_impl(const double* q0, std::size_t s0, const double* q1,
                                 std::size_t s1, const double* r, std::size_t sr, unsigned bits,
                                 double* out, std::size_t blocks, ScalarPair scalar,
                                 unsigned char* redone) {
    for (std::size_t b = 0; b < blocks * (8 / kLanes); ++b) {
        const std::size_t i0 = b * kLanes;
        const double* a = q0 + i0 * s0;
        const double* g = q1 + i0 * s1;
        Lanes in;
        load_rows(a, s0, in.x0, in.y0, in.h0);
        load_rows(g, s1, in.x1, in.y1, in.h1);
        in.r = load_radii(r + i0 * sr, sr);
        M redo{};
        const bool large = any(vmax(vabs(in.h0), vabs(in.h1)) > kSmallHeading);
        const V len = large ? shortest_lanes<true>(in, bits, redo)
                            : shortest_lanes<false>(in, bits, redo);
        const V scaled = len * in.r;
        double* o = out + i0;
        for (int k = 0; k < kLanes; ++k) o[k] = scaled[k];
        if (any(redo)) {
            for (int k = 0; k < kLanes; ++k)
                if (redo[k]) {
                    const std::size_t i = i0 + static_cast<std::size_t>(k);
                    o[k] = scalar(q0 + i * s0, q1 + i * s1, r[i * sr], bits);
                    if (redone) redone[i] = 1;
                }
        }
    }
}

}  // namespace
}  // namespace DUBTOUR_SIMD_ISA
}  // namespace dubtour
