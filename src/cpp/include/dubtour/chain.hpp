// The mission chain's dynamic programme: the best heading at every target of a fixed order,
// over a finite set of candidate headings per target.
//
// A mission is a chain start -> (A_1, a_1) -segment- (B_1, a_1) -> (A_2, a_2) ... -> goal, with
// A_i = T_i - approach_i u(a_i) and B_i = T_i + depart_i u(a_i). Each leg depends on two
// neighbouring headings only, so the best choice over the candidates is a shortest path
// through a layered graph: cost_i(m) = min_k cost_{i-1}(k) + D(B_{i-1}(k), A_i(m)). A layer is
// samples x samples Dubins lengths, worked out by the SIMD batch kernel (all of a candidate's
// links in one call: at ~30 ns a pair that is cheaper than ruling pairs out one by one), the
// candidates of a layer split between threads. The result is the programme's exact optimum over
// the candidates (ties to the lowest index, as NumPy's argmin).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "dubtour/kernel.hpp"
#include "dubtour/parallel.hpp"
#include "dubtour/simd/batch.hpp"

namespace dubtour {

struct Point {
    double x, y;
};

// One target of the chain: where it is and how long its constraint segment is either side.
struct ChainTarget {
    Point at;
    double approach, depart;
};

struct ChainProblem {
    Pose start, goal;
    std::vector<ChainTarget> targets;
    double radius;
    WordSet words;
};

// Entry and exit poses of a target flown with heading alpha.
struct SegmentEnds {
    Pose entry, exit;
};

inline SegmentEnds segment_ends(const ChainTarget& t, double alpha) {
    const double c = std::cos(alpha), s = std::sin(alpha);
    return {{t.at.x - t.approach * c, t.at.y - t.approach * s, alpha, c, s},
            {t.at.x + t.depart * c, t.at.y + t.depart * s, alpha, c, s}};
}

struct ProgrammeResult {
    std::vector<std::int64_t> choice;  // index into each target's candidates
    double cost = kInf;                // legs only (the constraint segments are constant)
    std::int64_t evaluations = 0;      // Dubins lengths computed
};

namespace chain_detail {

// The best way to reach `to` from any pose of `from` (each with its cost so far): every link's
// length by the batch kernel (SIMD blocks, dispatched at run time) into `scratch`, then the
// least total, ties to the lowest index (as NumPy's argmin). `from` holds (x, y, h) rows.
struct Relaxed {
    double cost;
    std::int64_t from;
};

inline Relaxed relax(const std::vector<double>& from, const std::vector<double>& cost,
                     const Pose& to, double r, WordSet words, std::vector<double>& scratch) {
    const std::size_t n = cost.size();
    scratch.resize(n);
    const double goal[3] = {to.x, to.y, to.h};
    const simd::Rows rows{from.data(), 3, goal, 0, &r, 0};
    simd::shortest(rows, words.bits, scratch.data(), 0, n, simd::active_level());
    Relaxed best{kInf, -1};
    for (std::size_t k = 0; k < n; ++k) {
        const double total = cost[k] + scratch[k];
        if (total < best.cost) best = {total, static_cast<std::int64_t>(k)};
    }
    return best;
}

}  // namespace chain_detail

// The best candidate heading at every target (candidates[i] for target i, none empty); each
// layer's candidates are shared between `workers` threads (0: every core).
inline ProgrammeResult best_headings(const ChainProblem& pb,
                                     const std::vector<std::vector<double>>& candidates,
                                     unsigned workers = 1) {
    using namespace chain_detail;
    const double r = pb.radius;
    ProgrammeResult out;
    const std::size_t n = pb.targets.size();
    if (n == 0 || candidates.size() != n) return out;
    std::vector<std::vector<std::int64_t>> back(n);
    std::vector<Pose> exits;
    std::vector<double> cost;
    for (std::size_t i = 0; i < n; ++i) {
        const std::vector<double>& cand = candidates[i];
        std::vector<Pose> entries(cand.size());
        std::vector<Pose> next_exits(cand.size());
        for (std::size_t m = 0; m < cand.size(); ++m) {
            const SegmentEnds e = segment_ends(pb.targets[i], cand[m]);
            entries[m] = e.entry;
            next_exits[m] = e.exit;
        }
        std::vector<double> next(cand.size());
        back[i].assign(cand.size(), -1);
        if (i == 0) {
            for (std::size_t m = 0; m < cand.size(); ++m)
                next[m] = pair_shortest(pb.start, entries[m], r, pb.words) * r;
            out.evaluations += static_cast<std::int64_t>(cand.size());
        } else {
            std::vector<double> rows(3 * exits.size());
            for (std::size_t k = 0; k < exits.size(); ++k) {
                rows[3 * k] = exits[k].x;
                rows[3 * k + 1] = exits[k].y;
                rows[3 * k + 2] = exits[k].h;
            }
            const std::size_t min_rows = std::max<std::size_t>(1, 16384 / exits.size());
            parallel_for(cand.size(), workers, min_rows, [&](std::size_t lo, std::size_t hi) {
                std::vector<double> scratch;
                for (std::size_t m = lo; m < hi; ++m) {
                    const Relaxed best = relax(rows, cost, entries[m], r, pb.words, scratch);
                    next[m] = best.cost;
                    back[i][m] = best.from;
                }
            });
            out.evaluations += static_cast<std::int64_t>(cand.size() * exits.size());
        }
        exits.swap(next_exits);
        cost.swap(next);
    }
    std::int64_t k = -1;
    for (std::size_t m = 0; m < exits.size(); ++m) {
        const double total = cost[m] + pair_shortest(exits[m], pb.goal, r, pb.words) * r;
        if (total < out.cost) {
            out.cost = total;
            k = static_cast<std::int64_t>(m);
        }
    }
    out.evaluations += static_cast<std::int64_t>(exits.size());
    if (k < 0) return out;
    out.choice.assign(n, -1);
    for (std::size_t i = n; i-- > 0;) {
        out.choice[i] = k;
        k = back[i][k];
    }
    return out;
}

}  // namespace dubtour
