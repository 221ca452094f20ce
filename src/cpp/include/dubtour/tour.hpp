// The exact single-target touring solver: the problem, what it works out at one heading, and
// its entry points.
//
// A tour flies from a start state to a goal state through a target T, crossing it straight with
// heading alpha from the entry A = T - la u to the exit B = T + lb u (u the heading's
// direction). Its length L(alpha) is the shortest allowed word of the inbound leg (start -> A),
// plus that of the outbound leg (B -> goal), plus la + lb; the solver finds the best alpha
// (within an optional window of headings) exactly: see tour_solver.cpp for its phases and
// tour_floors.hpp for the bounds that let it skip most of the work.
//
// Map of this header:
//   constants ........... widths and tolerances of the search (the Python side reads them)
//   TourProblem ......... one problem with named fields; its window test and constraint ends
//   evaluate_leg/_both .. both legs' word tables at one heading (the kernel's pair_words)
//   both_legs_in_lanes .. the same at many headings by the lanes kernel (simd/tables.hpp)
//   leg_slope ........... d(length of a leg's word)/d(alpha), from the costate
//   Knot ................ a heading evaluated: tables, signature, every word's length, L
//   Event ............... a wrap or an appearance of one word of one leg, with its two sides
//   illinois ............ the one root finder (events, stationary points, changes of word)
//   Workspace, solve .... the stores one thread reuses over its problems; the solver itself
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "dubtour/kernel.hpp"
#include "dubtour/simd/tables.hpp"

namespace dubtour {

// ---- constants of the search ----

// First half-width of the bracket kept around a refined event (radians of heading), widened
// tenfold until the two sides are on either side of the event.
constexpr double kEventHalfWidth = 1e-11;
// Knots this far inside an existence event carry the sign of the (square-root) slope there.
constexpr double kNudge = 1e-6;
// Knots closer than this are one cluster when looking for a word pair's discrete minimum.
constexpr double kNeighbourGap = 1e-7;
// Existence margin at which the side of an appearing word is placed.
constexpr double kExistMargin = 1e-14;
// Rounds of event search (each looks between the knots the previous one added).
constexpr int kEventRounds = 4;
// An event is left unrefined when its cell's floor is above the best knot by more than this
// (relative to 1 + the best length).
constexpr double kFloorSlack = 1e-7;

// Kinds of event; kPruned is added to the kind of an event left unrefined (its cell cannot hold
// the optimum): the pairs with its word are then only not smooth across that cell.
enum EventKind : int { kWrap = 0, kExist = 1, kPruned = 2 };

// x mod y with Python's sign convention (the result has the sign of y), as the search has
// always wrapped headings.
inline double py_mod(double x, double y) {
    double m = std::fmod(x, y);
    if (m != 0.0) {
        if ((y < 0.0) != (m < 0.0)) m += y;
    } else {
        m = std::copysign(0.0, y);
    }
    return m;
}

// ---- the problem ----

// The entry A and exit B of the constraint segment at one heading.
struct Ends {
    double ax, ay, bx, by;
};

struct TourProblem {
    Pose start, goal;        // the fixed ends (with their headings' cosines and sines)
    double tx, ty;           // the target T
    double r;                // turning radius
    double la, lb;           // approach (before T) and depart (after T) lengths
    double window_lo;        // allowed headings: the CCW arc from window_lo ...
    double window_span;      // ... of this length (2 pi: any heading)
    WordSet allowed;

    // u = (c, s) the heading's direction.
    Ends ends(double c, double s) const {
        return {tx - la * c, ty - la * s, tx + lb * c, ty + lb * s};
    }

    double lever(int leg) const { return leg == 0 ? la : lb; }

    bool inside(double alpha) const {
        if (window_span >= kTwoPi) return true;
        const double off = py_mod(alpha - window_lo, kTwoPi);
        return off <= window_span + 1e-15 || off >= kTwoPi - 1e-15;
    }
};

// Both legs' word tables at one heading (leg 0 inbound, 1 outbound).
using LegTables = std::array<WordTable, 2>;

// One leg's table at heading alpha (c, s its cosine and sine), for the `allowed` words only.
inline WordTable evaluate_leg(const TourProblem& pr, WordSet allowed, double alpha, double c,
                              double s, int leg) {
    const Ends e = pr.ends(c, s);
    if (leg == 0) return pair_words(pr.start, Pose{e.ax, e.ay, alpha, c, s}, pr.r, allowed);
    return pair_words(Pose{e.bx, e.by, alpha, c, s}, pr.goal, pr.r, allowed);
}

// c, s: cos(alpha) and sin(alpha), where the caller has them already.
inline LegTables evaluate_both(const TourProblem& pr, WordSet allowed, double alpha, double c,
                               double s) {
    return {evaluate_leg(pr, allowed, alpha, c, s, 0), evaluate_leg(pr, allowed, alpha, c, s, 1)};
}

inline LegTables evaluate_both(const TourProblem& pr, WordSet allowed, double alpha) {
    return evaluate_both(pr, allowed, alpha, std::cos(alpha), std::sin(alpha));
}

// n headings in columns (h, c, s: each heading, its cosine and sine) and the constraint's ends
// there (a, b), which both_legs_in_lanes fills in.
struct LaneHeadings {
    const double *h, *c, *s;
    double *ax, *ay, *bx, *by;
};

// Both legs at n headings (a multiple of simd::kTableLanes) by the lanes kernel `lanes`, as
// evaluate_both pairs them: leg 0 start -> (A, alpha) into to0, leg 1 (B, alpha) -> goal into
// to1 (simd/tables.hpp: arcs within arc_margin of pair_words'). fixed: 7 n doubles of scratch
// for the fixed ends' columns.
inline void both_legs_in_lanes(simd::PairWordsLanes lanes, const TourProblem& pr,
                               const LaneHeadings& col, double* fixed, double arc_margin,
                               const simd::LaneTables& to0, const simd::LaneTables& to1,
                               std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
        const Ends e = pr.ends(col.c[i], col.s[i]);
        col.ax[i] = e.ax, col.ay[i] = e.ay, col.bx[i] = e.bx, col.by[i] = e.by;
    }
    double* f[7];
    for (int k = 0; k < 7; ++k) f[k] = fixed + k * n;
    const double start[7] = {pr.start.x, pr.start.y, pr.start.h, pr.start.c,
                             pr.start.s, pr.goal.x,  pr.goal.y};
    for (int k = 0; k < 7; ++k) std::fill(f[k], f[k] + n, start[k]);
    const unsigned bits = pr.allowed.bits;
    lanes({f[0], f[1], f[2], f[3], f[4], col.ax, col.ay, col.h, col.c, col.s}, pr.r, bits,
          arc_margin, to0, n);
    // the goal's heading, cos and sin in the start's columns, which are free again
    std::fill(f[0], f[0] + n, pr.goal.h);
    std::fill(f[1], f[1] + n, pr.goal.c);
    std::fill(f[2], f[2] + n, pr.goal.s);
    lanes({col.bx, col.by, col.h, col.c, col.s, f[5], f[6], f[0], f[1], f[2]}, pr.r, bits,
          arc_margin, to1, n);
}

inline bool exists(const WordTable& t, int w) { return t.seg[w].t == t.seg[w].t; }

// The segment seg (0, 1, 2: t, p, q) of word w.
inline double segment(const WordTable& t, int w, int seg) {
    const Segments& s = t.seg[w];
    return seg == 0 ? s.t : (seg == 1 ? s.p : s.q);
}

// d(length of word w of the leg)/d(alpha), from the costate (NaN where it is undefined);
// c, s: cos(alpha) and sin(alpha).
inline double leg_slope(const TourProblem& pr, double alpha, double c, double s,
                        const WordTable& t, int leg, int w) {
    if (leg == 0) {
        // the end state (A, alpha) moves by (la (sin, -cos), 1) per radian of alpha
        const Costate k = costate({pr.start.x, pr.start.y, pr.start.h}, w, t.seg[w], pr.r);
        return pr.la * (k.lx * s - k.ly * c) + k.lh;
    }
    // the start state (B, alpha) moves by (lb (-sin, cos), 1); the gradient with respect to a
    // start state follows from invariance under rigid motions
    const Ends e = pr.ends(c, s);
    const Costate k = costate({e.bx, e.by, alpha}, w, t.seg[w], pr.r);
    const double g0h = -k.lh + k.lx * (pr.goal.y - e.by) - k.ly * (pr.goal.x - e.bx);
    return pr.lb * (k.lx * s - k.ly * c) + g0h;
}

inline double leg_slope(const TourProblem& pr, double alpha, const WordTable& t, int leg, int w) {
    return leg_slope(pr, alpha, std::cos(alpha), std::sin(alpha), t, leg, w);
}

// ---- knots and events ----

// A heading the solver has evaluated (its word tables apart, in Workspace::tables: what the
// scans over the knots read fits the first-level cache without them).
struct Knot {
    double alpha;
    std::array<double, 2> u;                     // cos(alpha), sin(alpha)
    std::uint64_t sig;                           // see signature() in tour_solver.cpp
    std::array<std::array<double, kWords>, 2> len;  // every word's length (inf where absent)
    double total;                                // L
    std::array<int, 2> best;                     // each leg's best word
    std::array<double, 2> runner_up;             // and the next shortest length
};

// A wrap of segment `seg` of word `word` of leg `leg` through 0 / 2 pi, or the word appearing
// (kind kExist); lo and hi are the knots just before and just after it (for a pruned event, the
// ends of its cell).
struct Event {
    int kind, leg, word, seg;
    double lo, hi;
    int lo_slot = -1, hi_slot = -1;  // the knots' slots in Workspace::knots (-1: unknown)
};

struct TourSolution {
    double alpha = kNaN;     // best heading in [0, 2 pi), NaN where no tour exists
    double total = kInf;     // its length L
    bool at_event = false;   // a breakpoint (one-sided limit at an event), else stationary
    std::int64_t evaluations = 0;  // headings evaluated (a leg's evaluation counts as one)
    // The tour at alpha where the search evaluated it there by pair_words (else legs is NaN):
    // the legs' length and each leg's shortest word (the first of equals), as LegsAt gives them.
    double legs = kNaN;
    std::array<int, 2> word = {kWords, kWords};
};

// A tour at one heading: the legs' length (inf where a leg has no word) and each leg's shortest
// word (the first of equals; kWords where the heading is not finite), from pair_words' tables:
// each word's length (t + p + q) r, NaN (absent) never the shortest.
struct LegsAt {
    double legs = kInf;
    std::array<int, 2> word = {kWords, kWords};
};

inline LegsAt legs_of(const LegTables& t, double r) {
    LegsAt out{0.0, {0, 0}};
    for (int leg = 0; leg < 2; ++leg) {
        double low = kInf;
        for (int w = 0; w < kWords; ++w) {
            const Segments& g = t[leg].seg[w];
            const double v = (g.t + g.p + g.q) * r;
            if (v < low) low = v, out.word[leg] = w;  // NaN (absent) never is
        }
        out.legs += low;
    }
    return out;
}

// ---- the root finder ----

inline bool same_sign(double a, double b) {
    return (a > 0.0 && b > 0.0) || (a < 0.0 && b < 0.0) || (a == 0.0 && b == 0.0);
}

// Root of f in [lo, hi] (f(lo) f(hi) < 0) by Illinois-modified regula falsi; f(x, c, s) is
// given the cosine and sine of x too. Each step adds one to `count`. Returns the end with the
// smaller |f|.
template <class F>
double illinois(F&& f, double lo, double hi, double flo, double fhi, double xtol,
                std::int64_t& count) {
    int side = 0;
    for (int it = 0; it < 60; ++it) {
        if (!(hi - lo > xtol * std::max(1.0, std::fabs(hi)) && flo != 0.0 && fhi != 0.0)) break;
        double x = hi - fhi * (hi - lo) / (fhi - flo);
        if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);  // also NaN
        const double c = std::cos(x), s = std::sin(x);
        ++count;
        const double fx = f(x, c, s);
        if (same_sign(fx, fhi)) {  // the root is left of x: x replaces hi
            if (side == 1) flo *= 0.5;
            fhi = fx;
            hi = x;
            side = 1;
        } else {
            if (side == -1) fhi *= 0.5;
            flo = fx;
            lo = x;
            side = -1;
        }
    }
    return std::fabs(flo) <= std::fabs(fhi) ? lo : hi;
}

// Where the difference of the lengths of words wa and wb of a leg changes sign in [lo, hi]
// (a change of the leg's best word without an event); flo, fhi that difference at the ends.
inline double word_change(const TourProblem& pr, int leg, int wa, int wb, double lo, double hi,
                          double flo, double fhi, std::int64_t& count) {
    WordSet two = WordSet::none();
    two.bits = static_cast<std::uint8_t>((1u << wa) | (1u << wb));
    return illinois(
        [&](double x, double c, double s) {
            const WordTable t = evaluate_leg(pr, two, x, c, s, leg);
            return (t.seg[wa].sum() - t.seg[wb].sum()) * pr.r;
        },
        lo, hi, flo, fhi, 1e-12, count);
}

// ---- the solver ----

// Every store the solver works in, for one problem at a time; they grow as a problem needs and
// keep their room for the next one. After a solve that keeps its analysis, knots[order[k]] for
// k < order.size() are the knots in heading order and `events` every event.
class Workspace {
  public:
    std::vector<Knot> knots;
    std::vector<LegTables> tables;  // by knot slot: both legs' word tables
    std::vector<int> order;
    std::vector<Event> events;
    std::vector<double> roots;
    std::vector<double> ka;      // the knots' headings by rank
    std::vector<double> sides;   // the sides of the refined events, sorted
    // by rank: the words (both legs' bits) with an event over the interval to the next knot
    std::vector<std::uint16_t> covered;
    std::vector<int> rank_of;  // by knot slot: its rank (-1: not in the order)
    std::vector<double> columns;  // headings and pairs for the lanes kernel
    std::vector<std::uint32_t> signatures;  // and its signatures (per leg)
    std::vector<unsigned char> doubt;       // and its flags (per leg)
    std::vector<unsigned char> ties;        // and its near ties (per leg)
    std::vector<double> nudged;             // the headings just inside appearances
    // per knot slot (none past its end): 1 while its tables are still the lanes kernel's
    // (within the solver's error margin of pair_words'), 0 once they are pair_words' own
    std::vector<unsigned char> approx;
};

// The best heading of one problem on a grid of `grid` cells. With `keep`, every event is
// refined (no pruning) and the workspace keeps the knots and events (the analysis).
TourSolution solve(const TourProblem& pr, int grid, bool keep, Workspace& ws);

}  // namespace dubtour
