// Exact block coordinate descent over the headings of a fixed-order chain.
//
// With its neighbours' headings fixed, the choice of target i's heading is a single-target tour
// from the previous exit (or the start) to the next entry (or the goal) through T_i: the exact
// touring solver (tour.hpp, `solve`) answers it globally. Targets of one parity do not share a
// leg, so all even targets are solved at once (split between threads), then all odd ones, and
// so on; a target moves only where its sub-problem's optimum is strictly shorter than its current
// two legs, so the chain never lengthens. The sweeps stop when one shortens the chain by no more
// than `tol` (relative to max(1, length)), or after `max_sweeps`.
//
// One heading at a time stalls where a target's optimum is a breakpoint of its sub-problem (a
// word of a leg just appearing, an arc just vanishing) whose edge moves with the neighbour's
// heading: the chain goes down along the edge, but every single move leaves it. A slide moves
// the pair along it (the neighbour searched, the target at its exact best for each); `descend`
// alternates sweeps with the slides of every such pair while they shorten the chain.
//
// Map: HeadingWindow, DescentResult; descent_detail (legs, sub-problems, one move, one slide);
// sweep, slide_pairs, descend.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "dubtour/chain.hpp"
#include "dubtour/parallel.hpp"
#include "dubtour/tour.hpp"

namespace dubtour {

// The headings a target may take: the counter-clockwise arc from lo of length span (0: the
// heading is fixed at lo; 2 pi or more: free).
struct HeadingWindow {
    double lo, span;
};

struct DescentResult {
    double cost = kInf;             // legs only, after the last sweep
    int sweeps = 0;                 // sweeps run
    std::int64_t evaluations = 0;   // headings evaluated by the single-target solves
};

namespace descent_detail {

inline double leg(const Pose& a, const Pose& b, double r, WordSet words) {
    return pair_shortest(a, b, r, words) * r;
}

// The legs of the chain flown with headings alpha (inf where a leg does not exist).
inline double chain_cost(const ChainProblem& pb, const std::vector<double>& alpha) {
    Pose q = pb.start;
    double total = 0.0;
    for (std::size_t i = 0; i < pb.targets.size(); ++i) {
        const SegmentEnds e = segment_ends(pb.targets[i], alpha[i]);
        total += leg(q, e.entry, pb.radius, pb.words);
        q = e.exit;
    }
    return total + leg(q, pb.goal, pb.radius, pb.words);
}

// One thread's solver stores, kept from call to call (a fresh one grows them anew).
inline Workspace& descent_workspace() {
    thread_local Workspace ws;
    return ws;
}

// Target i's sub-problem with its neighbours at alpha: from the previous exit to the next entry.
inline TourProblem sub_problem(const ChainProblem& pb, const std::vector<HeadingWindow>& win,
                               const std::vector<double>& alpha, std::size_t i) {
    const std::size_t n = pb.targets.size();
    const Pose from = i == 0 ? pb.start : segment_ends(pb.targets[i - 1], alpha[i - 1]).exit;
    const Pose to = i + 1 == n ? pb.goal : segment_ends(pb.targets[i + 1], alpha[i + 1]).entry;
    const ChainTarget& t = pb.targets[i];
    return TourProblem{from, to, t.at.x, t.at.y, pb.radius, t.approach, t.depart,
                       win[i].lo, std::min(win[i].span, kTwoPi), pb.words};
}

// The better heading of target i (its current one unless the exact optimum is shorter), and
// whether that optimum is a breakpoint (a one-sided limit at an event of the sub-problem).
struct Move {
    double alpha;
    std::int64_t evaluations;
    bool at_event;
};

inline Move best_move(const ChainProblem& pb, const std::vector<HeadingWindow>& win,
                      const std::vector<double>& alpha, std::size_t i, int grid) {
    const TourProblem pr = sub_problem(pb, win, alpha, i);
    const TourSolution s = solve(pr, grid, false, descent_workspace());
    const SegmentEnds e = segment_ends(pb.targets[i], alpha[i]);
    const double now = leg(pr.start, e.entry, pb.radius, pb.words) +
                       leg(e.exit, pr.goal, pb.radius, pb.words) + pr.la + pr.lb;
    const bool better = std::isfinite(s.total) && s.total < now;
    const bool here = better || std::fabs(std::remainder(s.alpha - alpha[i], kTwoPi)) <= 1e-9;
    return {better ? s.alpha : alpha[i], s.evaluations, s.at_event && here};
}

// The legs of the chain that touch target i or i + 1, with alpha (inf where one is missing).
inline double pair_cost(const ChainProblem& pb, const std::vector<double>& alpha, std::size_t i) {
    const std::size_t n = pb.targets.size();
    const Pose from = i == 0 ? pb.start : segment_ends(pb.targets[i - 1], alpha[i - 1]).exit;
    const Pose to = i + 2 == n ? pb.goal : segment_ends(pb.targets[i + 2], alpha[i + 2]).entry;
    const SegmentEnds a = segment_ends(pb.targets[i], alpha[i]);
    const SegmentEnds b = segment_ends(pb.targets[i + 1], alpha[i + 1]);
    return leg(from, a.entry, pb.radius, pb.words) + leg(a.exit, b.entry, pb.radius, pb.words) +
           leg(b.exit, to, pb.radius, pb.words);
}

// A slide first probes the leader this far either side (the first that gains decides the
// direction; none: no slide), then doubles the step while it gains, then narrows the last
// bracket by golden section, at most kSlideSteps steps.
constexpr double kSlideProbes[] = {1e-3, 1e-5, 1e-7};
constexpr int kSlideSteps = 40;

// A slide of the pair (i, i + 1) where `follower` (i or i + 1) sits at a breakpoint of its
// sub-problem: the other one's heading (the leader) moves, up to `width` rad, while the
// follower takes its exact best heading for each, so the pair moves along the edge that holds
// the follower (a word just appearing, an arc just vanishing), which a move of one heading at
// a time cannot follow. Applied where it shortens the legs of the pair by more than `gain`
// (absolute); returns whether it did.
inline bool slide(const ChainProblem& pb, const std::vector<HeadingWindow>& win,
                  std::vector<double>& alpha, std::size_t i, std::size_t follower, double width,
                  int grid, double gain, std::int64_t& evaluations) {
    const std::size_t leader = follower == i ? i + 1 : i;
    const double x0 = alpha[leader];
    double reach[2] = {width, width};  // how far the leader may go down, up (its window)
    if (win[leader].span < kTwoPi) {
        const double off = std::fmod(std::fmod(x0 - win[leader].lo, kTwoPi) + kTwoPi, kTwoPi);
        reach[0] = std::min(width, off);
        reach[1] = std::min(width, std::max(0.0, win[leader].span - off));
    }
    std::vector<double> trial = alpha;
    const ChainTarget& f = pb.targets[follower];
    const std::size_t n = pb.targets.size();
    const Pose from = i == 0 ? pb.start : segment_ends(pb.targets[i - 1], alpha[i - 1]).exit;
    const Pose to = i + 2 == n ? pb.goal : segment_ends(pb.targets[i + 2], alpha[i + 2]).entry;
    // the pair's legs with the leader at x0 + t and the follower at its best response: the
    // follower's two legs as the exact solver has them (never a word that exists at one heading
    // only, which a leg evaluated at that heading may still find), and the leader's other leg
    struct Point {
        double t, cost, response;
    };
    auto at = [&](double t) {
        trial[leader] = x0 + t;
        const TourProblem pr = sub_problem(pb, win, trial, follower);
        const TourSolution s = solve(pr, grid, false, descent_workspace());
        evaluations += s.evaluations;
        if (!std::isfinite(s.total)) return Point{t, kInf, alpha[follower]};
        const SegmentEnds e = segment_ends(pb.targets[leader], x0 + t);
        const double other = leader == i ? leg(from, e.entry, pb.radius, pb.words)
                                         : leg(e.exit, to, pb.radius, pb.words);
        return Point{t, s.total - f.approach - f.depart + other, s.alpha};
    };
    const double now = pair_cost(pb, alpha, i);
    Point best{0.0, now, alpha[follower]};
    double dir = 0.0;
    for (double h : kSlideProbes) {
        for (double d : {1.0, -1.0}) {
            if (h > reach[d > 0]) continue;
            const Point p = at(d * h);
            if (p.cost < now - gain) {
                best = p, dir = d;
                break;
            }
        }
        if (dir != 0.0) break;
    }
    if (dir == 0.0) return false;
    const double limit = reach[dir > 0];
    Point prev{0.0, now, alpha[follower]}, next = best;
    for (double h = 2.0 * std::fabs(best.t);; h *= 2.0) {  // expand while it gains
        next = at(dir * std::min(h, limit));
        if (next.cost >= best.cost) break;
        prev = best, best = next;
        if (std::fabs(next.t) >= limit) break;
    }
    // golden section on the bracket between prev and next (best inside or at an end)
    double lo = std::min(prev.t, next.t), hi = std::max(prev.t, next.t);
    constexpr double g = 0.6180339887498949;
    Point p1 = at(hi - g * (hi - lo)), p2 = at(lo + g * (hi - lo));
    for (int k = 0; k < kSlideSteps && hi - lo > 1e-12; ++k) {
        if (p1.cost <= p2.cost) {
            hi = p2.t, p2 = p1;
            p1 = at(hi - g * (hi - lo));
        } else {
            lo = p1.t, p1 = p2;
            p2 = at(lo + g * (hi - lo));
        }
    }
    for (const Point& p : {p1, p2})
        if (p.cost < best.cost) best = p;
    if (!(best.cost < now - gain)) return false;
    alpha[leader] = x0 + best.t;
    alpha[follower] = best.response;
    return true;
}

}  // namespace descent_detail

// Sweeps of single moves from `alpha` (in place) until one gains no more than tol.
// edge[i]: whether target i's last solve found a breakpoint optimum where it stands.
inline void sweep(const ChainProblem& pb, const std::vector<HeadingWindow>& win,
                  std::vector<double>& alpha, int grid, double tol, int max_sweeps,
                  unsigned workers, DescentResult& out, std::vector<char>& edge) {
    using namespace descent_detail;
    const std::size_t n = pb.targets.size();
    std::vector<std::size_t> parity[2];
    for (std::size_t i = 0; i < n; ++i)
        if (win[i].span > 0.0) parity[i % 2].push_back(i);
    std::vector<Move> moves;
    edge.assign(n, 0);
    while (out.sweeps < max_sweeps) {
        for (const std::vector<std::size_t>& idx : parity) {
            moves.assign(idx.size(), Move{0.0, 0, false});
            parallel_for(idx.size(), workers, 4, [&](std::size_t lo, std::size_t hi) {
                for (std::size_t j = lo; j < hi; ++j)
                    moves[j] = best_move(pb, win, alpha, idx[j], grid);
            });
            for (std::size_t j = 0; j < idx.size(); ++j) {
                alpha[idx[j]] = moves[j].alpha;
                out.evaluations += moves[j].evaluations;
                edge[idx[j]] = moves[j].at_event;
            }
        }
        ++out.sweeps;
        const double cost = chain_cost(pb, alpha);
        const double gain = out.cost - cost;
        out.cost = cost;
        if (!(gain > tol * std::max(1.0, std::fabs(cost)))) break;
    }
}

// Slides (descent_detail::slide) of every pair with a target at a breakpoint (edge[i], from
// the last sweep); returns how many shortened the chain.
inline int slide_pairs(const ChainProblem& pb, const std::vector<HeadingWindow>& win,
                       std::vector<double>& alpha, int grid, double width, double tol,
                       const std::vector<char>& edge, DescentResult& out) {
    using namespace descent_detail;
    const std::size_t n = pb.targets.size();
    const double gain = tol * std::max(1.0, std::fabs(out.cost));
    int moved = 0;
    for (std::size_t j = 0; j < n; ++j) {
        if (!edge[j]) continue;
        if (j > 0 && win[j - 1].span > 0.0)
            moved += slide(pb, win, alpha, j - 1, j, width, grid, gain, out.evaluations);
        if (j + 1 < n && win[j + 1].span > 0.0)
            moved += slide(pb, win, alpha, j, j, width, grid, gain, out.evaluations);
    }
    if (moved) out.cost = chain_cost(pb, alpha);
    return moved;
}

// Block coordinate descent from `alpha` (in place; one heading per target, within its window):
// sweeps of single moves until one gains no more than tol (relative), then slides of the pairs
// with a target at a breakpoint (over +-`width` rad), and again while the slides shorten the
// chain; at most max_sweeps sweeps in all.
inline DescentResult descend(const ChainProblem& pb, const std::vector<HeadingWindow>& win,
                             std::vector<double>& alpha, int grid, double tol, int max_sweeps,
                             double width, unsigned workers = 1) {
    DescentResult out;
    const std::size_t n = pb.targets.size();
    if (n == 0 || win.size() != n || alpha.size() != n) return out;
    out.cost = descent_detail::chain_cost(pb, alpha);
    std::vector<char> edge;
    do {
        sweep(pb, win, alpha, grid, tol, max_sweeps, workers, out, edge);
    } while (width > 0.0 && out.sweeps < max_sweeps &&
             slide_pairs(pb, win, alpha, grid, width, tol, edge, out) > 0);
    return out;
}

}  // namespace dubtour
