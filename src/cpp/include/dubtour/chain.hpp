// The mission chain's dynamic programme: the best heading per target over sampled candidates.
//
// A mission flies start -> (A_1, alpha_1) -segment- (B_1, alpha_1) -> (A_2, alpha_2) ... ->
// (B_n, alpha_n) -> goal, where A_i = T_i - la_i u(alpha_i) and B_i = T_i + lb_i u(alpha_i). Each
// leg depends on two neighbouring headings only, so over a set of candidate headings per target
// the best choice is a shortest path through a layered graph: layer i holds target i's
// candidates, the link from candidate k of layer i - 1 to candidate m of layer i costs the
// shortest Dubins length from B_{i-1}(k) to A_i(m). A min-plus sweep over the layers keeps, per
// candidate, the cheapest way to reach it and where it came from; the links are worked out as
// they are needed (no candidates x candidates matrix), the candidates of a layer split between
// threads.
//
// Map of this header:
//   ChainTarget ...... a target: its position, approach and depart, its candidate headings
//   ChainProblem ..... the start, the goal, the radius and allowed words, the targets in order
//   ChainSolution .... the candidate chosen per target, and the chain's length
//   solve_chain ...... the programme (the same minimum, and the same first-found ties, as a
//                      NumPy argmin over each link's matrix)
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "dubtour/kernel.hpp"
#include "dubtour/parallel.hpp"

namespace dubtour {

struct ChainTarget {
    double tx, ty, la, lb;
    const double* heading;  // candidate headings
    std::size_t count;

    // The entry A and exit B at candidate k.
    Pose entry(std::size_t k) const {
        const double a = heading[k], c = std::cos(a), s = std::sin(a);
        return Pose::of(tx - la * c, ty - la * s, a);
    }
    Pose exit(std::size_t k) const {
        const double a = heading[k], c = std::cos(a), s = std::sin(a);
        return Pose::of(tx + lb * c, ty + lb * s, a);
    }
};

struct ChainProblem {
    Pose start, goal;
    double r;
    WordSet allowed;
    std::vector<ChainTarget> targets;

    double link(const Pose& a, const Pose& b) const { return pair_shortest(a, b, r, allowed) * r; }
};

struct ChainSolution {
    std::vector<std::size_t> choice;  // candidate per target
    double cost = kInf;               // the legs' length (without the segments); inf: none
};

// Links per thread below which a layer stays on fewer threads.
constexpr std::size_t kMinLinksPerThread = 16384;

inline ChainSolution solve_chain(const ChainProblem& pb, unsigned workers) {
    const std::size_t n = pb.targets.size();
    ChainSolution out;
    if (n == 0) return out;
    std::vector<double> cost(pb.targets[0].count), next;
    for (std::size_t m = 0; m < cost.size(); ++m)
        cost[m] = pb.link(pb.start, pb.targets[0].entry(m));
    std::vector<std::vector<std::size_t>> back(n);
    for (std::size_t i = 1; i < n; ++i) {
        const ChainTarget& from = pb.targets[i - 1];
        const ChainTarget& to = pb.targets[i];
        std::vector<Pose> exits(from.count);
        for (std::size_t k = 0; k < from.count; ++k) exits[k] = from.exit(k);
        next.assign(to.count, kInf);
        back[i].assign(to.count, 0);
        const std::size_t min_cols = std::max<std::size_t>(1, kMinLinksPerThread / from.count);
        parallel_for(to.count, workers, min_cols, [&](std::size_t lo, std::size_t hi) {
            for (std::size_t m = lo; m < hi; ++m) {
                const Pose a = to.entry(m);
                double best = kInf;
                std::size_t arg = 0;
                for (std::size_t k = 0; k < from.count; ++k) {
                    const double v = cost[k] + pb.link(exits[k], a);
                    if (k == 0 || v < best) {  // the first of equals, as argmin
                        best = v;
                        arg = k;
                    }
                }
                next[m] = best;
                back[i][m] = arg;
            }
        });
        cost.swap(next);
    }
    const ChainTarget& last = pb.targets[n - 1];
    std::size_t arg = 0;
    for (std::size_t m = 0; m < last.count; ++m) {
        const double v = cost[m] + pb.link(last.exit(m), pb.goal);
        if (m == 0 || v < out.cost) {
            out.cost = v;
            arg = m;
        }
    }
    out.choice.assign(n, 0);
    for (std::size_t i = n; i-- > 0;) {
        out.choice[i] = arg;
        if (i > 0) arg = back[i][arg];
    }
    return out;
}

}  // namespace dubtour
