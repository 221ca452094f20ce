// Knife-edge optima: a heading that other implementations evaluate alike.
//
// Where the single-target optimum is a breakpoint it is a one-sided limit: an arc of a leg's
// word is 0 there (the other side has a full turn), or a word is just appearing (its existence
// quantity is 0). Code that wraps angles with a plain `% (2 pi)` turns an arc of -1e-17 into a
// full circle, code with a stricter existence test drops the word, and code with a looser one
// (OMPL accepts p^2 down to -1e-7 and snaps an arc within 5e-7 below a full turn to 0) finds a
// word or a short arc that is not there. So the optimum is reported a little inside the
// feasible side instead: at the smallest move from the infimum (either direction, on a ladder of
// steps doubling from kMoveStep0) after which, on both legs,
//
// - every turn of the best word is at least kArcMargin rad from 0 and from a full turn (and the
//   straight of an LSL or RSR at least kArcMargin radii: coincident circles leave its direction
//   to rounding), and no turn of any other word present is within kArcMargin below a full turn;
// - every allowed word exists with an existence margin of at least kExistClearance (1 + d^2),
//   d the leg's end-to-end distance in radii (its rounding grows like d^2), or is absent by at
//   least kAbsentMargin.
//
// The move may cost at most kMarginCost (1 + the infimum); where no step within that clears the
// margins (a degenerate problem), the infimum's heading is kept.
//
// clear_heading_exact climbs the ladder with pair_words at every heading; clear_heading (in
// tour_margin.cpp) takes four steps of both directions at once from the lanes kernel and calls
// pair_words only where the lanes' values could decide otherwise: the same headings, lengths
// and evaluation counts, bit for bit.
#pragma once

#include <cmath>
#include <cstdint>

#include "dubtour/tour.hpp"

namespace dubtour {

constexpr double kArcMargin = 1e-6;
constexpr double kExistClearance = 1e-10;
constexpr double kAbsentMargin = 2e-7;
constexpr double kMarginCost = 1e-4;
constexpr double kMoveStep0 = 1e-11;  // the solver puts an event's side within ~1e-11 rad of it
constexpr int kMoveSteps = 38;        // 1e-11 ... 1.4 rad, doubling

// The tour's length at heading alpha, and whether both legs clear the margins there.
struct Clearance {
    double total;
    bool ok;
    LegsAt at{};  // the tour there (its legs and words)
};

namespace margin_detail {

// One leg (its table, and its ends' squared distance in radii): does it clear the margins.
// slack > 0 loosens every arc's test by that much (never a margin's): a table whose arcs are
// within slack of pair_words' fails it only where pair_words' fails the exact test.
inline bool leg_clear(const WordTable& t, WordSet allowed, double d2, int best,
                      double slack = 0.0) {
    const auto turns = [&](int w, double out[3]) {
        out[0] = t.seg[w].t;
        out[1] = w >= RLR ? t.seg[w].p : kPi;  // a CCC middle arc is a turn too
        out[2] = t.seg[w].q;
    };
    double tb[3];
    turns(best, tb);
    const double low = kArcMargin - slack, high = kTwoPi - kArcMargin + slack;
    bool ok = tb[0] >= low && tb[1] >= low && tb[2] >= low;
    ok = ok && (best >= LSR || t.seg[best].p >= low);  // LSL, RSR: the straight
    for (int w = 0; w < kWords && ok; ++w) {
        double tw[3];
        turns(w, tw);
        for (const double v : tw) ok = ok && !(v > high);
        const double m = t.margin[w];
        const bool clear = m >= kExistClearance * (1.0 + d2) || m <= -kAbsentMargin;
        ok = ok && (clear || !allowed.has(w));
    }
    return ok;
}

// The squared distance in radii between a leg's ends.
inline double ends_d2(double x0, double y0, double x1, double y1, double r) {
    const double dx = x1 - x0, dy = y1 - y0;
    return (dx * dx + dy * dy) / (r * r);
}

}  // namespace margin_detail

inline Clearance clearance(const TourProblem& pr, double alpha) {
    using namespace margin_detail;
    const double c = std::cos(alpha), s = std::sin(alpha);
    const LegTables tabs = evaluate_both(pr, pr.allowed, alpha, c, s);
    const Ends e = pr.ends(c, s);
    const double ends[2][4] = {{pr.start.x, pr.start.y, e.ax, e.ay},
                               {e.bx, e.by, pr.goal.x, pr.goal.y}};
    const LegsAt at = legs_of(tabs, pr.r);
    const double total = at.legs + pr.la + pr.lb;
    bool ok = std::isfinite(total);
    for (int leg = 0; leg < 2 && ok; ++leg) {
        const double* p = ends[leg];
        ok = leg_clear(tabs[leg], pr.allowed, ends_d2(p[0], p[1], p[2], p[3], pr.r), at.word[leg]);
    }
    return {total, ok, at};
}

// The heading and length to report for the solver's optimum (alpha, total); evaluations counts
// the headings evaluated. legs: the tour at the heading, where the ladder evaluated it there by
// pair_words (a breakpoint), else legs.legs is NaN.
struct Cleared {
    double heading, length;
    std::int64_t evaluations;
    LegsAt legs{kNaN, {kWords, kWords}};
};

// The ladder of moves: step k (kMoveStep0 2^k) in direction j (0: -, 1: +) is the heading
// py_mod(alpha -/+ step, 2 pi).
inline double ladder_heading(double alpha, int k, int j) {
    const double step = kMoveStep0 * std::ldexp(1.0, k);
    return py_mod(alpha + (j == 0 ? -step : step), kTwoPi);
}

// The heading and length to report for the solver's optimum (alpha, total), the ladder climbed
// with probe(k, j, x): the Clearance at ladder heading x, or one that decides alike (a length
// more than the budget above total, or total itself and not ok).
template <class Probe>
Cleared clear_on_ladder(const TourProblem& pr, double alpha, double total, bool at_event,
                        Probe&& probe) {
    Cleared out{alpha, total, 0};
    if (!std::isfinite(alpha) || !at_event) return out;
    ++out.evaluations;
    const Clearance here = clearance(pr, alpha);
    out.legs = here.at;  // kept where no move clears the margins
    if (here.ok) return out;
    const double budget = kMarginCost * (1.0 + total);
    bool looking[2] = {true, true};  // per direction (-, +): every step so far within budget
    for (int k = 0; k < kMoveSteps && (looking[0] || looking[1]); ++k) {
        double best_t = kInf, best_x = kNaN;
        for (int j = 0; j < 2; ++j) {
            if (!looking[j]) continue;
            const double x = ladder_heading(alpha, k, j);
            const Clearance c = probe(k, j, x);
            ++out.evaluations;
            const bool within = c.total - total <= budget;  // false for inf and NaN
            if (!within) looking[j] = false;
            if (c.ok && within && c.total < best_t) {  // on a tie of the step, the cheaper side
                best_t = c.total;
                best_x = x;
                out.legs = c.at;  // (an ok clearance is pair_words')
            }
        }
        if (std::isfinite(best_t)) {
            out.heading = best_x;
            out.length = best_t;
            return out;
        }
    }
    return out;
}

// The ladder with pair_words at every heading: the reference.
inline Cleared clear_heading_exact(const TourProblem& pr, double alpha, double total,
                                   bool at_event) {
    return clear_on_ladder(pr, alpha, total, at_event,
                           [&](int, int, double x) { return clearance(pr, x); });
}

// The same, with the lanes kernel where the CPU has it (tour_margin.cpp): the same bits.
Cleared clear_heading(const TourProblem& pr, double alpha, double total, bool at_event);

}  // namespace dubtour
