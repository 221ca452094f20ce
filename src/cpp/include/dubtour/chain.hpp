// The mission chain's dynamic programme: the best heading at every target of a fixed order,
// over a finite set of candidate headings per target.
//
// A mission is a chain start -> (A_1, a_1) -segment- (B_1, a_1) -> (A_2, a_2) ... -> goal, with
// A_i = T_i - approach_i u(a_i) and B_i = T_i + depart_i u(a_i). Each leg depends on two
// neighbouring headings only, so the best choice over the candidates is a shortest path
// through a layered graph: cost_i(m) = min_k cost_{i-1}(k) + D(B_{i-1}(k), A_i(m)). The layers
// are samples x samples Dubins lengths each; most of them cannot win. A leg is never shorter
// than the straight line between its ends, so a pair whose cost_{i-1}(k) plus that distance is
// already no better than the best found for m is skipped; the candidates k are tried in order
// of cost_{i-1}, so the best is found early and the scan stops once cost_{i-1}(k) alone is too
// much. The result is the programme's exact optimum (ties to the lowest index, as a plain scan).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <vector>

#include "dubtour/kernel.hpp"
#include "dubtour/parallel.hpp"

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

inline double distance(const Pose& a, const Pose& b) {
    const double dx = b.x - a.x, dy = b.y - a.y;
    return std::sqrt(dx * dx + dy * dy);
}

// Shortest length from every pose in `from` (with its cost so far) to `to`: the best cost and
// the index that gives it (-1 if none).
struct Relaxed {
    double cost;
    std::int64_t from;
};

inline Relaxed relax(const std::vector<Pose>& from, const std::vector<double>& cost,
                     const std::vector<std::int64_t>& by_cost, const Pose& to, double r,
                     WordSet words, std::int64_t& evaluations) {
    Relaxed best{kInf, -1};
    for (const std::int64_t k : by_cost) {
        const double ck = cost[k];
        if (ck > best.cost || std::isinf(ck)) break;  // sorted: no later k can win
        // a leg is at least its chord (shrunk by more than the rounding of a length)
        if (ck + distance(from[k], to) * (1.0 - 1e-12) > best.cost) continue;
        const double total = ck + pair_shortest(from[k], to, r, words) * r;
        ++evaluations;
        if (total < best.cost || (total == best.cost && k < best.from)) best = {total, k};
    }
    return best;
}

inline std::vector<std::int64_t> order_by(const std::vector<double>& cost) {
    std::vector<std::int64_t> idx(cost.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::stable_sort(idx.begin(), idx.end(),
                     [&](std::int64_t a, std::int64_t b) { return cost[a] < cost[b]; });
    return idx;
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
            const std::vector<std::int64_t> by_cost = order_by(cost);
            std::vector<std::int64_t> evaluations(cand.size(), 0);
            parallel_for(cand.size(), workers, 16, [&](std::size_t lo, std::size_t hi) {
                for (std::size_t m = lo; m < hi; ++m) {
                    const Relaxed best = relax(exits, cost, by_cost, entries[m], r, pb.words,
                                               evaluations[m]);
                    next[m] = best.cost;
                    back[i][m] = best.from;
                }
            });
            for (const std::int64_t e : evaluations) out.evaluations += e;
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
