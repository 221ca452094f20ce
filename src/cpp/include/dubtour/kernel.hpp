// The six-word Dubins kernel: every word of one pair of states, and the flight of one segment.
//
// This is the one implementation of the geometry in dubtour; everything else (the NumPy API,
// the touring solver, the mission chain) calls it. Each word is solved in the normalised frame
// of Shkel & Lumelsky / Walker: the start moved to the origin, the line to the goal as the x
// axis and lengths divided by the radius, so a pair of states becomes (d, a, b) and each word
// has a closed form for its three normalised segment lengths (t, p, q); the path length is
// r (t + p + q). Every step of those closed forms is one small function below (the frame, the
// straights, the existence margins, each word's direction and segments); the full table
// (pair_words) and the pruned shortest length (pair_shortest) call the same ones, so the two
// give the same bits.
//
// Map of this header:
//   constants ............ tolerances of the closed forms (the same values the Python side reads)
//   Pose, Frame .......... a state with its heading's cosine and sine; a pair in the normal frame
//   frame/straights/exist  the intermediates every word shares (no transcendental call but sqrt)
//   one function per word  lsl(), rsr(), lsr(), rsl(), rlr(), lrl(): the word's (t, p, q)
//   pair_words ........... all six words and their existence margins
//   pair_shortest ........ the shortest allowed word, solving only the words that can win
//   advance, costate ..... flying one segment; the gradient of a word's length at its end
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace dubtour {

constexpr double kPi = 3.14159265358979311599796346854;  // the double nearest pi
constexpr double kTwoPi = 2.0 * kPi;
constexpr double kInvTwoPi = 1.0 / kTwoPi;
constexpr double kHalfPi = 0.5 * kPi;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A segment within this many radians of a full turn is a zero segment (rounding of atan2).
constexpr double kWrapSnap = 1e-10;
// Tolerance on the existence tests (p^2 >= 0 for LSR/RSL, |cos| <= 1 for CCC).
constexpr double kExistTol = 1e-10;
// Same-side turning circles closer than this many radii coincide: the path is one arc.
constexpr double kCoincide = 1e-10;
// Below this p^2 (LSR/RSL), or this close to -1 for the cosine of a CCC middle arc, the
// straight is empty (the middle arc exactly pi): near tangency a rounding error e in p^2 moves
// the straight sqrt(p^2) by e / (2 p), while an empty straight misses the goal by only ~p^2 / 4
// radii, so the path closes to ~3e-12 r either way.
constexpr double kTangentClamp = 1e-11;

enum Word : int { LSL = 0, RSR = 1, LSR = 2, RSL = 3, RLR = 4, LRL = 5 };
constexpr int kWords = 6;

// Curvature sign of each segment of each word (+1 left, 0 straight, -1 right).
constexpr double kCurvature[kWords][3] = {
    {1, 0, 1}, {-1, 0, -1}, {1, 0, -1}, {-1, 0, 1}, {-1, 1, -1}, {1, -1, 1}};

// A set of allowed words, one bit per word in Word order.
struct WordSet {
    std::uint8_t bits = 0x3f;
    constexpr bool has(int w) const { return (bits >> w) & 1u; }
    static constexpr WordSet all() { return WordSet{0x3f}; }
    static constexpr WordSet only(int w) { return WordSet{static_cast<std::uint8_t>(1u << w)}; }
    static constexpr WordSet none() { return WordSet{0}; }
};

// Normalised segment lengths of a word (radii for arcs, radii for the straight): NaN where absent.
struct Segments {
    double t = kNaN, p = kNaN, q = kNaN;
    double sum() const { return t + p + q; }
};

// A state with its heading's cosine and sine (a caller that keeps one end fixed, such as the
// touring solver, computes them once).
struct Pose {
    double x, y, h, c, s;
    static Pose of(double x, double y, double h) { return {x, y, h, std::cos(h), std::sin(h)}; }
};

// The pair in the normalised frame: distance in radii, unit vector to the goal, and cosines and
// sines of the frame's angles a = h0 - th and b = h1 - th (th the direction to the goal), from
// products: no atan2 is spent on th.
struct Frame {
    double d, ux, uy, ca, sa, cb, sb;
};

// The common tangents of the same-side circles: (tl, y) joins the two left circles, (tr, -y) the
// two right ones, in radii; pl and pr are LSL's and RSR's straights.
struct Straights {
    double tl, tr, y, pl, pr;
};

// The existence quantities, which cost no transcendental call: p^2 of LSR and RSL, and the
// cosine of the middle arc of RLR and LRL.
struct Existence {
    double p2_lsr, p2_rsl, cos_rlr, cos_lrl;
};

// Everything one pair shares between its words.
struct PairGeometry {
    Frame f;
    Straights st;
    Existence ex;
};

// Each word's existence margin: >= 0 where it exists (inf for LSL and RSR, p^2 for LSR and RSL,
// 1 - |cos| of the middle arc for RLR and LRL; the kernel accepts down to -kExistTol).
using Margins = std::array<double, kWords>;

// All six words of a pair (NaN segments for an absent or excluded word) and their margins.
struct WordTable {
    std::array<Segments, kWords> seg;
    Margins margin;
};

// x wrapped into [0, 2 pi); a value within kWrapSnap below a full turn gives 0. The turns are
// counted on x + kWrapSnap, so a value a hair below a full turn gets one turn more and its (tiny
// negative) remainder is clamped to 0. NaN stays NaN.
inline double mod2pi(double x) {
    double out = x - std::floor((x + kWrapSnap) * kInvTwoPi) * kTwoPi;
    return out <= 0.0 ? 0.0 : out;  // and -0.0 (from x = -0.0) is 0.0
}

// ---- the pieces of the closed forms ----

inline Frame frame(const Pose& a, const Pose& b, double r) {
    const double dx = b.x - a.x, dy = b.y - a.y;
    const double dist = std::sqrt(dx * dx + dy * dy);
    double ux = 1.0, uy = 0.0;  // coincident positions: any frame will do, take th = 0
    if (dist > 0.0) {
        ux = dx / dist;
        uy = dy / dist;
    }
    return {dist / r, ux, uy, a.c * ux + a.s * uy, a.s * ux - a.c * uy, b.c * ux + b.s * uy,
            b.s * ux - b.c * uy};
}

inline Straights straights(const Frame& f) {
    const double dm = f.sa - f.sb;
    const double y = f.cb - f.ca;
    const double tl = f.d + dm, tr = f.d - dm;
    return {tl, tr, y, std::sqrt(tl * tl + y * y), std::sqrt(tr * tr + y * y)};
}

inline Existence existence(const Frame& f) {
    const double cab = f.ca * f.cb + f.sa * f.sb;
    const double d2 = f.d * f.d;
    const double y2 = 2.0 * f.d * (f.sa + f.sb);
    const double mixed = d2 - 2.0 + 2.0 * cab;
    const double ccc = 6.0 - d2 + 2.0 * cab;
    const double x2 = 2.0 * f.d * (f.sa - f.sb);
    return {mixed + y2, mixed - y2, (ccc + x2) * 0.125, (ccc - x2) * 0.125};
}

inline PairGeometry pair_geometry(const Pose& a, const Pose& b, double r) {
    const Frame f = frame(a, b, r);
    return {f, straights(f), existence(f)};
}

inline Margins margins_of(const Existence& e) {
    return {kInf, kInf, e.p2_lsr, e.p2_rsl, 1.0 - std::fabs(e.cos_rlr),
            1.0 - std::fabs(e.cos_lrl)};
}

// atan2 as a parameter: the exact one for lengths, a cheap one for the lower bounds.
struct ExactAtan2 {
    double operator()(double y, double x) const { return std::atan2(y, x); }
};

// World direction of the straight of LSL ((tx, ty) = (tl, y), p = pl) or RSR ((tr, -y), pr).
// Coincident circles leave it to rounding noise: take the start heading (one arc, t = 0).
template <class Atan2>
inline double same_side_direction(double tx, double ty, double p, double h0, const Frame& f,
                                  Atan2 atan2) {
    if (p < kCoincide) return h0;
    return atan2(tx * f.uy + ty * f.ux, tx * f.ux - ty * f.uy);
}

inline double left_direction(const PairGeometry& g, double h0) {
    return same_side_direction(g.st.tl, g.st.y, g.st.pl, h0, g.f, ExactAtan2{});
}

inline double right_direction(const PairGeometry& g, double h0) {
    return same_side_direction(g.st.tr, -g.st.y, g.st.pr, h0, g.f, ExactAtan2{});
}

// (t, p, q) of a CSC word whose straight has direction theta: t = mod2pi(sign_t (theta - h0)),
// q = mod2pi(sign_q (theta - h1)); (sign_t, sign_q) = (+1, -1) LSL, (-1, +1) RSR, (+1, +1) LSR,
// (-1, -1) RSL (a sign flip is exact: the same bits as writing h1 - theta).
inline Segments csc(double p, double theta, double sign_t, double sign_q, double h0, double h1) {
    return {mod2pi(sign_t * (theta - h0)), p, mod2pi(sign_q * (theta - h1))};
}

// The straight of LSR or RSL from its p^2; NaN where the word is absent (the circles overlap).
inline double mixed_straight(double p2) {
    if (p2 + kExistTol < 0.0) return kNaN;
    double pp = p2 > 0.0 ? p2 : 0.0;
    if (pp < kTangentClamp) pp = 0.0;
    return std::sqrt(pp);
}

// World direction of the straight of LSR (sign = +1) or RSL (sign = -1) of length p. In the
// frame it is atan2(y, x) + sign atan2(2, p) with (x, y) = (d + sign (sa + sb), -sign (ca + cb));
// the two angles are added as vectors, and the frame's rotation too: one atan2 in all.
template <class Atan2>
inline double mixed_direction(double sign, double p, const Frame& f, Atan2 atan2) {
    const double x = f.d + sign * (f.sa + f.sb);
    const double y = -sign * (f.ca + f.cb);
    const double fx = x * p - sign * 2.0 * y, fy = y * p + sign * 2.0 * x;
    return atan2(fx * f.uy + fy * f.ux, fx * f.ux - fy * f.uy);
}

// The middle arc of RLR or LRL from its cosine c; NaN where absent (end circles more than four
// radii apart). It is the arc longer than pi (Dubins: a shorter middle arc is never optimal),
// 2 pi - acos(c), in [pi, 2 pi]; a full turn (c = 1) is the empty arc.
inline double ccc_middle(double c) {
    if (std::fabs(c) > 1.0 + kExistTol) return kNaN;
    double pc = std::fmin(std::fmax(c, -1.0), 1.0);
    if (pc < kTangentClamp - 1.0) pc = -1.0;  // a middle arc of exactly pi, not acos of rounding
    return pc >= 1.0 ? 0.0 : kTwoPi - std::acos(pc);
}

// (t, p, q) of RLR or LRL from its middle arc p. u is the first turn before wrapping of the
// same-side CSC word (RSR for RLR, LSL for LRL: they share the angle), ab is h0 - h1 for RLR and
// h1 - h0 for LRL.
inline Segments ccc(double p, double u, double ab) {
    const double t = mod2pi(u + 0.5 * p);
    return {t, p, mod2pi(ab - t + p)};
}

// ---- one function per word ----

inline Segments lsl(const PairGeometry& g, const Pose& a, const Pose& b) {
    return csc(g.st.pl, left_direction(g, a.h), 1.0, -1.0, a.h, b.h);
}

inline Segments rsr(const PairGeometry& g, const Pose& a, const Pose& b) {
    return csc(g.st.pr, right_direction(g, a.h), -1.0, 1.0, a.h, b.h);
}

inline Segments lsr(const PairGeometry& g, const Pose& a, const Pose& b) {
    const double p = mixed_straight(g.ex.p2_lsr);
    if (std::isnan(p)) return {};
    return csc(p, mixed_direction(1.0, p, g.f, ExactAtan2{}), 1.0, 1.0, a.h, b.h);
}

inline Segments rsl(const PairGeometry& g, const Pose& a, const Pose& b) {
    const double p = mixed_straight(g.ex.p2_rsl);
    if (std::isnan(p)) return {};
    return csc(p, mixed_direction(-1.0, p, g.f, ExactAtan2{}), -1.0, -1.0, a.h, b.h);
}

inline Segments rlr(const PairGeometry& g, const Pose& a, const Pose& b) {
    const double p = ccc_middle(g.ex.cos_rlr);
    if (std::isnan(p)) return {};
    return ccc(p, a.h - right_direction(g, a.h), a.h - b.h);
}

inline Segments lrl(const PairGeometry& g, const Pose& a, const Pose& b) {
    const double p = ccc_middle(g.ex.cos_lrl);
    if (std::isnan(p)) return {};
    return ccc(p, left_direction(g, a.h) - a.h, b.h - a.h);
}

inline Segments word_segments(int w, const PairGeometry& g, const Pose& a, const Pose& b) {
    switch (w) {
        case LSL: return lsl(g, a, b);
        case RSR: return rsr(g, a, b);
        case LSR: return lsr(g, a, b);
        case RSL: return rsl(g, a, b);
        case RLR: return rlr(g, a, b);
        default: return lrl(g, a, b);
    }
}

// ---- one pair ----

inline Margins pair_margins(const Pose& a, const Pose& b, double r) {
    return margins_of(existence(frame(a, b, r)));
}

// Normalised (t, p, q) of the allowed words (NaN elsewhere) and all six existence margins.
// The straights' directions are shared between the CSC and CCC words of a side.
inline WordTable pair_words(const Pose& a, const Pose& b, double r, WordSet allowed) {
    const PairGeometry g = pair_geometry(a, b, r);
    WordTable out;
    out.margin = margins_of(g.ex);
    if (allowed.has(LSL) || allowed.has(LRL)) {
        const double thl = left_direction(g, a.h);
        if (allowed.has(LSL)) out.seg[LSL] = csc(g.st.pl, thl, 1.0, -1.0, a.h, b.h);
        const double p = allowed.has(LRL) ? ccc_middle(g.ex.cos_lrl) : kNaN;
        if (!std::isnan(p)) out.seg[LRL] = ccc(p, thl - a.h, b.h - a.h);
    }
    if (allowed.has(RSR) || allowed.has(RLR)) {
        const double thr = right_direction(g, a.h);
        if (allowed.has(RSR)) out.seg[RSR] = csc(g.st.pr, thr, -1.0, 1.0, a.h, b.h);
        const double p = allowed.has(RLR) ? ccc_middle(g.ex.cos_rlr) : kNaN;
        if (!std::isnan(p)) out.seg[RLR] = ccc(p, a.h - thr, a.h - b.h);
    }
    if (allowed.has(LSR)) out.seg[LSR] = lsr(g, a, b);
    if (allowed.has(RSL)) out.seg[RSL] = rsl(g, a, b);
    return out;
}

// ---- lower bounds for the pruned minimum ----
// pair_shortest bounds every word from below by its t + p + q with each angle replaced by a cheap
// approximation less its error bound, solves the word of least bound exactly, and stops when no
// other bound is below the best length: the approximations decide only what is solved, never
// what is returned. The coefficients are least-squares fits made for dubtour; the errors are
// bounds with a margin of five or more over the largest error measured on 10^7 points (atan on
// [0, 1]: 1.7e-6; acos on [0, 1]: 6.4e-7).
namespace bounds {

constexpr double kAtanErr = 1e-5;
constexpr double kAcosErr = 5e-6;
// A turn sum is bounded by its residue mod 2 pi less kSlack radians (more than the two
// kWrapSnap snaps of t and q plus the rounding of headings up to ~1e5 rad), and the bound is
// shrunk by kShrink (more than the rounding of t + p + q).
constexpr double kSlack = 1e-9;
constexpr double kSlackPerRad = 4e-15;
constexpr double kShrink = 1.0 - 1e-15;

// atan2(y, x) to within kAtanErr (NaN for the zero vector): odd polynomial of degree 11 in
// min/max of |x|, |y|, then the octant.
struct LowAtan2 {
    double operator()(double y, double x) const {
        const double ax = std::fabs(x), ay = std::fabs(y);
        const double a = std::fmin(ax, ay) / std::fmax(ax, ay);
        const double s = a * a;
        double r = a * (0.9999772208550559 +
                        s * (-0.3326228445215216 +
                             s * (0.19354041774325845 +
                                  s * (-0.11642650559588 +
                                       s * (0.05264732635668964 + s * -0.01171911368149939)))));
        r = ay > ax ? kHalfPi - r : r;
        r = x < 0.0 ? kPi - r : r;
        return y < 0.0 ? -r : r;
    }
};

// acos(x) to within kAcosErr for x in [-1, 1]: sqrt(1 - |x|) times a quintic.
inline double low_acos(double x) {
    const double ax = std::fabs(x);
    const double r =
        std::sqrt(1.0 - ax) *
        (1.5707956893999624 +
         ax * (-0.21454280952951105 +
               ax * (0.08817098356870674 +
                     ax * (-0.04592699918030524 +
                           ax * (0.02061976099289839 + ax * -0.004911038860985685)))));
    return x < 0.0 ? kPi - r : r;
}

// A lower bound on mod2pi(z) for any z within err of x: 0 where that could wrap or snap (or x
// is NaN), else mod2pi(x) - err.
inline double turn_low(double x, double err) {
    const double m = mod2pi(x);
    const bool ok = (m >= err) & (m <= kTwoPi - 2.0 * err);
    return ok ? m - err : 0.0;
}

inline double csc_low(double p, double theta, double sign_t, double sign_q, double h0, double h1,
                      double err) {
    return (p + turn_low(sign_t * (theta - h0), err) + turn_low(sign_q * (theta - h1), err)) *
           kShrink;
}

// Lower bound on t + p + q of a CCC word from the cosine c of its middle arc (inf where absent)
// and u, its first turn before wrapping, to within err.
inline double ccc_low(double c, double u, double ab, double err) {
    if (std::fabs(c) > 1.0 + kExistTol) return kInf;
    double pc = std::fmin(std::fmax(c, -1.0), 1.0);
    if (pc < kTangentClamp - 1.0) pc = -1.0;
    const double p = pc >= 1.0 ? 0.0 : kTwoPi - low_acos(pc);
    const double e = err + 0.5 * kAcosErr;
    return (p - kAcosErr + turn_low(u + 0.5 * p, e) + turn_low(ab - u + 0.5 * p, e)) * kShrink;
}

// A lower bound of every word's t + p + q (inf for an excluded or absent word).
inline std::array<double, kWords> word_bounds(const PairGeometry& g, const Pose& a, const Pose& b,
                                              WordSet allowed) {
    const double err = kAtanErr + kSlack + kSlackPerRad * (std::fabs(a.h) + std::fabs(b.h));
    const LowAtan2 low;
    const double al = same_side_direction(g.st.tl, g.st.y, g.st.pl, a.h, g.f, low);
    const double ar = same_side_direction(g.st.tr, -g.st.y, g.st.pr, a.h, g.f, low);
    std::array<double, kWords> out;
    out[LSL] = allowed.has(LSL) ? csc_low(g.st.pl, al, 1.0, -1.0, a.h, b.h, err) : kInf;
    out[RSR] = allowed.has(RSR) ? csc_low(g.st.pr, ar, -1.0, 1.0, a.h, b.h, err) : kInf;
    const double p_lsr = allowed.has(LSR) ? mixed_straight(g.ex.p2_lsr) : kNaN;
    out[LSR] = std::isnan(p_lsr)
                   ? kInf
                   : csc_low(p_lsr, mixed_direction(1.0, p_lsr, g.f, low), 1.0, 1.0, a.h, b.h, err);
    const double p_rsl = allowed.has(RSL) ? mixed_straight(g.ex.p2_rsl) : kNaN;
    out[RSL] = std::isnan(p_rsl) ? kInf
                                 : csc_low(p_rsl, mixed_direction(-1.0, p_rsl, g.f, low), -1.0,
                                           -1.0, a.h, b.h, err);
    out[RLR] = allowed.has(RLR) ? ccc_low(g.ex.cos_rlr, a.h - ar, a.h - b.h, err) : kInf;
    out[LRL] = allowed.has(LRL) ? ccc_low(g.ex.cos_lrl, al - a.h, b.h - a.h, err) : kInf;
    return out;
}

}  // namespace bounds

// Shortest normalised length over the allowed words (inf if none): the minimum of the sums
// t + p + q of pair_words, bit for bit, at a fraction of its cost. Each word first gets a lower
// bound; the words are then solved exactly in increasing order of their bounds, until the next
// bound is no less than the best length found: the words left cannot be shorter. Since the
// bounds are within ~1e-5 of the lengths, nearly always one word is solved.
inline double pair_shortest(const Pose& a, const Pose& b, double r, WordSet allowed) {
    const PairGeometry g = pair_geometry(a, b, r);
    std::array<double, kWords> bound = bounds::word_bounds(g, a, b, allowed);
    double best = kInf;
    for (;;) {
        int w = 0;
        double low = bound[0];
        for (int i = 1; i < kWords; ++i) {  // selects, not branches
            const bool less = bound[i] < low;
            w = less ? i : w;
            low = less ? bound[i] : low;
        }
        if (!(low < best)) break;  // the words left cannot win (inf: none left)
        bound[w] = kInf;
        const double s = word_segments(w, g, a, b).sum();
        best = s < best ? s : best;
    }
    return best;
}

// ---- flight and costate ----

struct State {
    double x, y, h;
};

// State after flying arc length s with curvature sign k from st. Turns and straights share one
// formula: the chord is s sinc(turn / 2) long and points along the mean heading; exact, and
// accurate for arcs of any size down to zero.
inline State advance(const State& st, double k, double s, double r) {
    const double turn = k * s / r;
    const double half = 0.5 * std::fabs(turn);
    const double chord = half == 0.0 ? s : s * std::sin(half) / half;
    const double mid = st.h + 0.5 * turn;
    return {st.x + chord * std::cos(mid), st.y + chord * std::sin(mid), st.h + turn};
}

// Gradient of a word's length with respect to its end state (Pontryagin's costate).
struct Costate {
    double lx, ly, lh;
    static Costate undefined() { return {kNaN, kNaN, kNaN}; }
};

// Lengthening segment i moves the end state rigidly with the state at the end of that segment,
// so the gradient solves lambda_xy . u_i + (k_i / r) lambda_h(e_i) = 1 at every segment end e_i,
// with lambda_h(e) = lambda_h(end) - lambda_xy x (end - e). At both junctions the turn rate
// changes while H stays 1, so lambda_h vanishes there: lambda_xy is parallel to the chord
// c = e_2 - e_1 and H = 1 at e_1 scales it, lambda_xy = c / (c . u_1). Undefined (NaN) where the
// chord is degenerate (an empty straight between tangent circles, a CCC middle arc of exactly
// pi: there the length has an infinite slope). For a CSC word it is closed: lambda_xy is the
// straight's direction h0 + k_0 t, and lambda_h(end) is the last arc's offset from the
// straight's line, k_2 r (1 - cos q).
inline Costate costate(const State& start, int w, const Segments& sg, double r) {
    const double* k = kCurvature[w];
    if (k[1] == 0.0) {
        if (!(sg.p > 1e-12)) return Costate::undefined();
        const double h1 = start.h + k[0] * sg.t;
        return {std::cos(h1), std::sin(h1), k[2] * r * (1.0 - std::cos(sg.q))};
    }
    const State e1 = advance(start, k[0], sg.t * r, r);
    const State e2 = advance(e1, k[1], sg.p * r, r);
    const State e3 = advance(e2, k[2], sg.q * r, r);
    const double cx = e2.x - e1.x, cy = e2.y - e1.y;
    const double dot = cx * std::cos(e1.h) + cy * std::sin(e1.h);
    if (!(std::fabs(dot) > 1e-12 * r)) return Costate::undefined();
    const double lx = cx / dot, ly = cy / dot;
    return {lx, ly, lx * (e3.y - e1.y) - ly * (e3.x - e1.x)};
}

}  // namespace dubtour
