// The solver's pruning bounds: lower bounds of a word's length, and of L over the tours using
// it, within one cell (the interval between two neighbouring knots), from the tables at the
// cell's two ends only.
//
// The event search (tour_solver.cpp) leaves an event unrefined when its cell cannot hold the
// optimum: the floor of L over the tours using the event's word is above the best knot in the
// heading window. Most events of a problem are far from its optimum, so this saves most of the
// refinement.
//
// Map of this header:
//   csc_rate ........ the largest slope of a CSC word's length
//   ccc_gap/_middle . a CCC word's end-circle distance and middle arc, each from the other
//   sweep ........... how far the outer arcs can turn near an appearance
//   word_floor ...... floor of one word's length over a cell
//   chord_floor ..... floor of a leg's end-to-end distance over a cell
//   LazyCellFloors .. each word's floor and each leg's least floor over a cell, as asked for
//   cell_floors ..... all of them at once
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "dubtour/kernel.hpp"
#include "dubtour/tour.hpp"

namespace dubtour {
namespace floors {

// Largest |d length / d alpha| of a CSC word of the leg: |lever| + 2r (the costate's position
// part is a unit vector, its heading part the distance to the straight's line, at most 2r on an
// arc tangent to it).
inline double csc_rate(const TourProblem& pr, int leg) {
    return std::fabs(pr.lever(leg)) + 2.0 * pr.r;
}

// Distance D (radii) of a CCC word's end circles from its middle arc p and existence margin
// 1 - |cos p| (cos p is positive where p is above 3 pi / 2).
inline double ccc_gap(double p, double margin) {
    const double cp = p >= 1.5 * kPi ? 1.0 - margin : margin - 1.0;
    return std::sqrt(std::max(8.0 * (1.0 - cp), 0.0));
}

// A CCC word's middle arc 2 pi - acos(1 - D^2 / 8) for end circles D radii apart (pi where they
// are too far apart for the word, the arc it tends to there).
inline double ccc_middle_at(double d) {
    return kTwoPi - std::acos(std::min(std::max(1.0 - 0.125 * d * d, -1.0), 1.0));
}

// How far the first and last arcs of word w can turn, through the term that moves fast where
// the word appears, within a cell where the end circles' centre distance D moves by at most dd
// radii; p is the word's middle segment at the end where it exists and margin its existence
// margin there.
//
// LSR / RSL: the tangent direction is the line of centres plus atan2(2, p), p the straight
// (sqrt(D^2 - 4)), which lies between 0 (as the word disappears) and sqrt((D + dd)^2 - 4).
// RLR / LRL: the outer arcs carry half the middle arc p = 2 pi - acos(1 - D^2 / 8), which lies
// between pi (as the word disappears) and its value at D - dd. The slower turn of the line of
// centres and of the heading is the caller's to add.
inline double sweep(double p, double margin, int w, double dd) {
    if (w < RLR) {
        const double d = std::sqrt(p * p + 4.0) + dd;
        const double p_max = std::sqrt(d * d - 4.0);
        return std::max(std::atan2(p, 2.0), std::atan2(2.0, p) - std::atan2(2.0, p_max));
    }
    const double p_max = ccc_middle_at(std::max(ccc_gap(p, margin) - dd, 0.0));
    return 0.5 * std::max(p - kPi, p_max - p);
}

// A lower bound of the length of word w of a leg for alpha in a cell of `width` radians whose
// ends have the leg's tables t0 and t1, or -inf where none is known.
//
// Where a word is smooth in alpha (no event) its length moves at a bounded rate:
// - CSC: at most csc_rate per radian;
// - CCC: the length is r (n + 2 p), n the net turning (its rate is 1) and p the middle arc,
//   which falls as the distance D of the end circles' centres grows; D moves by at most
//   |lever| / r + 1 per radian, so p stays above its value at the largest D the cell allows.
// With at most one event of the word in the cell every piece reaches an end of the cell, and the
// bound holds from there. Where the word exists at one end only, an arc might still wrap before
// it disappears unless the arcs there are clear of 0 and 2 pi by more than they can turn (sweep,
// plus the turn of the line of centres and of the heading). A word present at neither end is
// taken as absent from the cell, as the event search does.
//
// pad widens the tests on arcs (a wrap, the clearance) for tables whose arcs may be off by up
// to pad / 4 (the solver's approximate grid knots): a bound found with it then holds, and is
// within 5 r (the arcs' error) of the same bound from exact tables (three arcs in the length,
// twice the middle arc in a CCC word's term); 0 for exact tables.
inline double word_floor(const TourProblem& pr, const WordTable& t0, const WordTable& t1,
                         double width, int leg, int w, double pad = 0.0) {
    const bool e0 = exists(t0, w), e1 = exists(t1, w);
    if (!(e0 || e1)) return kInf;
    const double r = pr.r;
    const double rate = std::fabs(pr.lever(leg)) / r;  // the moving end's, in radii
    if (e0 && e1) {
        int n = 0;
        for (int seg = 0; seg < 3; ++seg)
            if (kCurvature[w][seg] != 0.0 &&
                std::fabs(segment(t1, w, seg) - segment(t0, w, seg)) > kPi - pad)
                ++n;
        if (n > 1) return -kInf;
    } else {
        const WordTable& t = e0 ? t0 : t1;
        const double clear = sweep(t.seg[w].p, t.margin[w], w, (rate + 1.0) * width) +
                             (rate + 2.0) * width + 0.01 + pad;
        for (double a : {t.seg[w].t, t.seg[w].q})
            if (!(clear <= a && a <= kTwoPi - clear)) return -kInf;
    }
    double floor = kInf;
    for (const WordTable* t : {&t0, &t1}) {
        if (!exists(*t, w)) continue;
        double v = t->seg[w].sum() * r;
        if (w < RLR) {
            v -= csc_rate(pr, leg) * width;
        } else {
            const double p = t->seg[w].p;
            if (p < kPi - 1e-9) return -kInf;  // the empty middle arc of coincident circles
            const double p_low = ccc_middle_at(ccc_gap(p, t->margin[w]) + (rate + 1.0) * width);
            v -= (width + 2.0 * std::max(p - p_low, 0.0)) * r;
        }
        floor = std::min(floor, v);
    }
    return floor;
}

// |(dx, dy)|: the plain square root where its square is finite (a floor needs no correctly
// rounded hypot, which cost 2 % of a problem), hypot where it would overflow.
inline double distance(double dx, double dy) {
    const double d2 = dx * dx + dy * dy;
    return std::isfinite(d2) ? std::sqrt(d2) : std::hypot(dx, dy);
}

// A lower bound of the distance between a leg's two ends for alpha in [lo, hi] (e0, e1 the
// constraint's ends at lo and hi): the moving end (A or B) travels |lever| per radian.
inline double chord_floor(const TourProblem& pr, const Ends& e0, const Ends& e1, double lo,
                          double hi, int leg) {
    double d0, d1;
    if (leg == 0) {
        d0 = distance(e0.ax - pr.start.x, e0.ay - pr.start.y);
        d1 = distance(e1.ax - pr.start.x, e1.ay - pr.start.y);
    } else {
        d0 = distance(e0.bx - pr.goal.x, e0.by - pr.goal.y);
        d1 = distance(e1.bx - pr.goal.x, e1.by - pr.goal.y);
    }
    return 0.5 * (d0 + d1 - std::fabs(pr.lever(leg)) * (hi - lo));
}

// The floors of one cell, each worked out when first asked for (an event's cell needs the
// floor of its word and the least floor of the other leg, seldom all twelve): word(leg, w) of
// the length of word w of the leg, least(leg) of the leg's shortest length. The tours using word
// w on one leg are then at least word(leg, w) + least(1 - leg) + la + lb long there
// (tours_with). The cell lies between headings lo < hi (no knot between), with both legs'
// tables a and b at its ends (copied: the caller's store may move) and u0, u1 the cosines and
// sines of lo and hi; pad as for word_floor.
class LazyCellFloors {
  public:
    LazyCellFloors(const TourProblem& pr, const LegTables& a, const LegTables& b, double lo,
                   double hi, std::array<double, 2> u0, std::array<double, 2> u1,
                   double pad = 0.0)
        : pr_(pr), a_(a), b_(b), lo_(lo), hi_(hi), pad_(pad), e0_(pr.ends(u0[0], u0[1])),
          e1_(pr.ends(u1[0], u1[1])) {}

    double word(int leg, int w) {
        if (!(known_[leg] >> w & 1u)) {
            if (!(chord_known_ >> leg & 1u)) {
                chord_[leg] = chord_floor(pr_, e0_, e1_, lo_, hi_, leg);
                chord_known_ |= 1u << leg;
            }
            word_[leg][w] =
                std::max(word_floor(pr_, a_[leg], b_[leg], hi_ - lo_, leg, w, pad_), chord_[leg]);
            known_[leg] |= 1u << w;
        }
        return word_[leg][w];
    }

    double least(int leg) {
        double out = kInf;
        for (int w = 0; w < kWords; ++w) out = std::min(out, word(leg, w));
        return out;
    }

    double tours_with(int leg, int w) { return word(leg, w) + least(1 - leg) + (pr_.la + pr_.lb); }

  private:
    const TourProblem& pr_;
    const LegTables a_, b_;
    const double lo_, hi_, pad_;
    const Ends e0_, e1_;
    std::array<std::array<double, kWords>, 2> word_{};
    std::array<double, 2> chord_{};
    std::array<unsigned, 2> known_{};  // bit w: word_[leg][w] is worked out
    unsigned chord_known_ = 0;         // bit leg: chord_[leg] is
};

// Every floor of one cell at once (for the tests of the floors through the bindings).
struct CellFloors {
    std::array<std::array<double, kWords>, 2> word;
    std::array<double, 2> least;
    double tours_with(const TourProblem& pr, int leg, int w) const {
        return word[leg][w] + least[1 - leg] + (pr.la + pr.lb);
    }
};

inline CellFloors cell_floors(const TourProblem& pr, const LegTables& a, const LegTables& b,
                              double lo, double hi) {
    LazyCellFloors lazy(pr, a, b, lo, hi, {std::cos(lo), std::sin(lo)},
                        {std::cos(hi), std::sin(hi)});
    CellFloors out;
    for (int leg = 0; leg < 2; ++leg) {
        for (int w = 0; w < kWords; ++w) out.word[leg][w] = lazy.word(leg, w);
        out.least[leg] = lazy.least(leg);
    }
    return out;
}

}  // namespace floors
}  // namespace dubtour
