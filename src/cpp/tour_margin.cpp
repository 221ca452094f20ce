// clear_heading: the ladder of tour_margin.hpp with four steps of both directions (eight
// headings) a call of the lanes kernel (simd/tables.hpp), and pair_words only where the lanes'
// values could decide otherwise than pair_words' would.
//
// A lanes table differs from pair_words' only in its arcs, each by at most the arc margin m,
// where the kernel does not flag the lane (near 0, half and a full turn); its margins, and so
// which words exist, are the same bits. So at a heading of the ladder:
// - a best word is the same where the kernel sees no near tie of it (LaneTables::tie);
// - the tour's length is within 6 r m (three arcs a leg) of pair_words', so where it is above
//   the budget by more than that, pair_words' is too: the direction stops there;
// - where it is within the budget by more than that, and the legs fail the margins' tests even
//   with every arc's test loosened by m (leg_clear's slack), pair_words' legs fail them too;
// - everywhere else (and where the kernel flags a lane) the heading is evaluated by
//   pair_words, as clear_heading_exact evaluates every heading: the same decisions in the same
//   order, so the same heading, length and count, bit for bit.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "dubtour/simd/tables.hpp"
#include "dubtour/tour_margin.hpp"

namespace dubtour {
namespace {

constexpr int kStepsABlock = static_cast<int>(simd::kTableLanes) / 2;

class LanesLadder {
public:
    LanesLadder(const TourProblem& pr, double alpha, double total, simd::PairWordsLanes lanes,
                double arc_margin)
        : pr_(pr), alpha_(alpha), total_(total), budget_(kMarginCost * (1.0 + total)),
          lanes_(lanes), m_(arc_margin), len_error_(8.0 * pr.r * arc_margin) {}

    // tour_margin.hpp's probe: the Clearance at ladder heading x (step k, direction j), or one
    // that decides alike.
    Clearance operator()(int k, int j, double x) {
        if (k < first_ || k >= first_ + kStepsABlock) fill(k);
        const int i = 2 * (k - first_) + j;
        if (doubt_[0][i] | doubt_[1][i] | tie_[0][i] | tie_[1][i]) return clearance(pr_, x);
        const int b0 = rank_[0][i], b1 = rank_[1][i];
        const double t = len_[i][0][b0] + len_[i][1][b1] + pr_.la + pr_.lb;
        if (!std::isfinite(t)) return {kInf, false};  // a leg without a word: exact
        const double rounding = 8.0 * kEps * (std::fabs(t) + std::fabs(total_) + budget_);
        const double over = t - total_ - budget_;
        if (over > len_error_ + rounding) return {kInf, false};  // beyond the budget
        if (-over > len_error_ + rounding && !may_clear(i, b0, b1)) return {total_, false};
        return clearance(pr_, x);
    }

private:
    static constexpr double kEps = std::numeric_limits<double>::epsilon();
    static constexpr std::size_t kN = simd::kTableLanes;

    // Steps k0 .. k0 + kStepsABlock - 1, both directions, by the lanes kernel (steps past the
    // last repeat it).
    void fill(int k0) {
        first_ = k0;
        for (std::size_t i = 0; i < kN; ++i) {
            const int k = std::min(k0 + static_cast<int>(i / 2), kMoveSteps - 1);
            h_[i] = ladder_heading(alpha_, k, static_cast<int>(i % 2));
            c_[i] = std::cos(h_[i]);
            s_[i] = std::sin(h_[i]);
        }
        double fixed[7 * kN];
        both_legs_in_lanes(lanes_, pr_, {h_, c_, s_, ax_, ay_, bx_, by_}, fixed, m_, into(0),
                           into(1), kN);
    }

    simd::LaneTables into(int leg) {
        constexpr std::size_t stride = sizeof(LegTables) / sizeof(double);
        constexpr std::size_t len_stride = 2 * kWords;
        return {&tab_[0][leg].seg[0].t, tab_[0][leg].margin.data(), doubt_[leg],
                len_[0][leg],           sig_[leg],                  stride,
                stride,                 len_stride,                 rank_[leg],
                runner_up_[leg],        1,                          1,
                tie_[leg],              2.0 * len_error_};  // the solver's near-tie margin
    }

    // Could both legs of lane i clear the margins (each arc's test loosened by m)?
    bool may_clear(int i, int b0, int b1) const {
        using margin_detail::ends_d2;
        using margin_detail::leg_clear;
        const double d0 = ends_d2(pr_.start.x, pr_.start.y, ax_[i], ay_[i], pr_.r);
        const double d1 = ends_d2(bx_[i], by_[i], pr_.goal.x, pr_.goal.y, pr_.r);
        return leg_clear(tab_[i][0], pr_.allowed, d0, b0, m_) &&
               leg_clear(tab_[i][1], pr_.allowed, d1, b1, m_);
    }

    const TourProblem& pr_;
    const double alpha_, total_, budget_;
    const simd::PairWordsLanes lanes_;
    const double m_, len_error_;
    int first_ = -kMoveSteps;
    double h_[kN], c_[kN], s_[kN], ax_[kN], ay_[kN], bx_[kN], by_[kN];
    LegTables tab_[kN];
    double len_[kN][2][kWords];
    double runner_up_[2][kN];
    int rank_[2][kN];
    std::uint32_t sig_[2][kN];  // (not used)
    unsigned char doubt_[2][kN], tie_[2][kN];
};

}  // namespace

Cleared clear_heading(const TourProblem& pr, double alpha, double total, bool at_event) {
    const simd::PairWordsLanes lanes = simd::active_pair_words_lanes();
    const double m = simd::lanes_arc_margin(pr.start.h, pr.goal.h);
    if (!lanes || !(m > 0.0)) return clear_heading_exact(pr, alpha, total, at_event);
    LanesLadder probe(pr, alpha, total, lanes, m);
    return clear_on_ladder(pr, alpha, total, at_event, probe);
}

}  // namespace dubtour
